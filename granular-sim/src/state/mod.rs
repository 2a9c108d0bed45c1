//! The state of an assembly: the grains, the sheared cell, the boundary in y (Lees-Edwards
//! images or rough walls) and the packings the runs start from.

pub mod boundary;
pub mod cell;
pub mod grains;
pub mod packing;
pub mod sizes;
pub mod walls;
