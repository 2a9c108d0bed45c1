//! Measurements: block means with their standard errors and the steady-shear summary built
//! from them, and the exact coarse graining of grains and contacts into layers.

pub mod layers;
pub mod replicas;
pub mod summary;
