//! One module a command: its arguments and what it runs.

pub(crate) mod analyze;
pub(crate) mod bench;
pub(crate) mod collide;
pub(crate) mod fit;
pub(crate) mod reproduce;
pub(crate) mod run;
pub(crate) mod shear;
pub(crate) mod sweep;
pub(crate) mod transient;
