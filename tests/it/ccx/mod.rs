//! CalculiX runs of kinematics-only decks.

mod kinematics;
