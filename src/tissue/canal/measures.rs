//! The stenosis measures of the canal model (canal-model §8).
