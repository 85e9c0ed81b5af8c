//! Readers and writers of MSD output text (AnyBody `AnyOutputFile`, OpenSim storage, our CSV).
