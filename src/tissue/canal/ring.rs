//! The heated L4 foramen ring (canal-model §7.3, §10.4).
