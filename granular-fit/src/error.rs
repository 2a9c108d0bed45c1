//! Errors of a fit: each names what was wrong, with its value.

/// Why a fit was refused or could not give an answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// No more data points than parameters: no degree of freedom is left for the errors.
    #[error(
        "{points} data points leave no degree of freedom for {parameters} parameters (the errors need more points than parameters)"
    )]
    TooFewPoints {
        /// Points given.
        points: usize,
        /// Parameters of the model.
        parameters: usize,
    },
    /// x and y of different lengths.
    #[error("x has {x} values but y has {y}")]
    LengthMismatch {
        /// Length of x.
        x: usize,
        /// Length of y.
        y: usize,
    },
    /// NaN or infinite data.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFiniteData {
        /// Which column.
        what: &'static str,
        /// Which row.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Every y is the same: the shape parameters are unidentifiable.
    #[error("all {count} y values equal {value}: the model's shape cannot be identified")]
    ConstantData {
        /// Number of points.
        count: usize,
        /// The common value.
        value: f64,
    },
    /// Data outside the domain of the model (a power law needs x, y > 0).
    #[error("{what}[{index}] = {value}: {requirement}")]
    OutOfDomain {
        /// Which column.
        what: &'static str,
        /// Which row.
        index: usize,
        /// The value.
        value: f64,
        /// What the model needs.
        requirement: &'static str,
    },
    /// The Jacobian at the solution is singular: parameters are correlated or unidentifiable.
    #[error(
        "singular Jacobian at the solution (condition {condition:.3e}): parameters {parameters} are not identifiable from these data"
    )]
    SingularJacobian {
        /// Names of the parameters in the null space.
        parameters: String,
        /// `sigma_max / sigma_min`.
        condition: f64,
    },
    /// A parameter vector of the wrong length.
    #[error("{given} starting values for a model of {expected} parameters")]
    WrongParameterCount {
        /// Given.
        given: usize,
        /// Expected.
        expected: usize,
    },
    /// The model evaluated to NaN or infinity at the starting point.
    #[error("the model is not finite at the starting point (residual {index} = {value})")]
    NonFiniteStart {
        /// Row.
        index: usize,
        /// Value.
        value: f64,
    },
    /// A solver option out of range.
    #[error("{name} = {value} must be {requirement}")]
    InvalidOption {
        /// Option.
        name: &'static str,
        /// Value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A quantity of the fit overflowed: the data lie beyond the model's floating-point range.
    #[error("the {what} is not finite: the data lie beyond the model's floating-point range")]
    NotFinite {
        /// What overflowed.
        what: &'static str,
    },
    /// An error from argmin.
    #[error("argmin: {0}")]
    Argmin(String),
}

impl From<argmin::core::Error> for FitError {
    fn from(error: argmin::core::Error) -> Self {
        Self::Argmin(error.to_string())
    }
}
