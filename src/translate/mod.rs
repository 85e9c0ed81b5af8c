//! VKS history → ABAQUS / CalculiX deck: reference points, local systems, amplitudes, BCs, steps.
