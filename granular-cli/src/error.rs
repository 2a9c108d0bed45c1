//! What a command can fail with: the engine's, the fits' and the analysis's errors, each naming
//! the value, the flag or the file and the limit.

use granular_sim::SimError;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A run, an input or an output of the engine.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A fit was refused or failed.
    #[error(transparent)]
    Fit(#[from] granular_fit::FitError),
    /// The reproduction's analysis.
    #[error(transparent)]
    Verification(#[from] verification::Error),
}

/// A combination of flags or values that cannot be run.
pub fn invalid(message: impl Into<String>) -> Error {
    Error::Sim(SimError::Invalid(message.into()))
}
