//! Errors of the simulator: each names the value and the limit.

use granular_core::ParameterError;

/// Why a run was refused or stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A contact-law parameter or state was refused by the core.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// A contact the core refused in a step (coincident centres, too deep an overlap).
    #[error("the contact of grains {i} and {j} at step {step}: {source}")]
    Contact {
        /// The pair's first grain, by its identifier.
        i: usize,
        /// The second.
        j: usize,
        /// Steps taken before the one refused.
        step: u64,
        /// The core's reason.
        source: ParameterError,
    },
    /// A combination of options that cannot be run.
    #[error("{0}")]
    Invalid(String),
    /// NaN or infinity in the state.
    #[error("non-finite state: {what} of grain {grain} at step {step}")]
    NonFinite {
        /// Which variable.
        what: &'static str,
        /// Which grain.
        grain: usize,
        /// Which step.
        step: usize,
    },
    /// An input file that cannot be read or parsed.
    #[error("{path}: {message}")]
    Input {
        /// The file.
        path: String,
        /// What is wrong, with the line and column.
        message: String,
    },
    /// An output that cannot be written.
    #[error("cannot write {path}: {message}")]
    Output {
        /// The file or folder.
        path: String,
        /// Why.
        message: String,
    },
    /// An integration whose result is not a measurement: energy created, or a ledger that does
    /// not close to its bound.
    #[error("failed integration: {0}")]
    FailedIntegration(String),
    /// A collision that did not end within the step budget.
    #[error(
        "the collision did not end within {steps} steps (t = {time}): overdamped, or the grains stick"
    )]
    NoSeparation {
        /// Steps taken.
        steps: usize,
        /// Time reached.
        time: f64,
    },
}

impl SimError {
    /// An output file or folder at `path` that could not be written, and why.
    pub fn output(path: &std::path::Path, why: impl std::fmt::Display) -> Self {
        Self::Output {
            path: path.display().to_string(),
            message: why.to_string(),
        }
    }

    /// An input file at `path` that could not be read or parsed, and why.
    pub fn input(path: &std::path::Path, why: impl std::fmt::Display) -> Self {
        Self::Input {
            path: path.display().to_string(),
            message: why.to_string(),
        }
    }
}
