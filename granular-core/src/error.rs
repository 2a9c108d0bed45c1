//! Errors: each names the parameter, its value and the limit it broke.

/// Why a parameter, a state or a time step was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ParameterError {
    /// A quantity that must be finite and strictly positive (radius, mass, stiffness).
    #[error("{name} = {value} must be finite and greater than 0 (and not subnormal)")]
    NotPositive {
        /// Which parameter.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that must be finite and not negative (damping, friction).
    #[error("{name} = {value} must be finite and at least 0")]
    Negative {
        /// Which parameter.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A coefficient of restitution outside (0, 1].
    #[error("restitution e = {value} must lie in (0, 1]")]
    Restitution {
        /// The value given.
        value: f64,
    },
    /// A quantity outside its admissible interval.
    #[error("{name} = {value} must lie in [{min}, {max}]")]
    OutOfRange {
        /// Which parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// NaN or infinity in a state variable.
    #[error("{name} is not finite ({value})")]
    NotFinite {
        /// Which state variable.
        name: &'static str,
        /// The offending component.
        value: f64,
    },
    /// Two bodies of infinite mass (two wall grains): the effective mass is infinite and the
    /// contact moves nothing it could integrate.
    #[error(
        "both bodies have infinite mass: the effective mass of the contact is infinite (a contact needs at least one body of finite mass)"
    )]
    BothFixed,
    /// Two centres at the same point: the contact normal is undefined.
    #[error("the centres coincide (distance {distance}): the contact normal is undefined")]
    CoincidentCentres {
        /// Distance between the centres.
        distance: f64,
    },
    /// An overlap deeper than [`crate::MAX_OVERLAP_FRACTION`] of the smaller radius.
    #[error(
        "overlap {overlap} exceeds {fraction} of the smaller radius {radius} (limit {limit}): grains have passed through each other or the time step is far too large"
    )]
    OverlapTooDeep {
        /// The overlap found.
        overlap: f64,
        /// The smaller radius of the pair.
        radius: f64,
        /// The admissible fraction of that radius.
        fraction: f64,
        /// `fraction * radius`.
        limit: f64,
    },
    /// A time step above the stability limit of the law.
    #[error("time step dt = {dt} exceeds the stability limit {limit} of this contact law")]
    TimeStepTooLarge {
        /// The step asked for.
        dt: f64,
        /// The limit 2 (sqrt(1 + zeta^2) - zeta) / omega of the stiffest contact expected.
        limit: f64,
    },
    /// A restitution target that the damping model cannot reach.
    #[error(
        "restitution {target} cannot be reached by this damping model (reachable: [{lowest}, 1])"
    )]
    Unreachable {
        /// The target e.
        target: f64,
        /// The lowest e the calibration found.
        lowest: f64,
    },
}
