//! The writers of what the commands produce: Markdown and terminal tables, CSV, JSON and PNG
//! plots.

pub(crate) mod accuracy;
pub(crate) mod plot;
pub(crate) mod reproduce;
pub(crate) mod sweep;
pub(crate) mod transient;
