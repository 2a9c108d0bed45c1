//! What a run may ask for, and why: the limits every protocol checks before it starts, so that
//! no input gives a panic, a run that never ends, or a number that looks like a measurement and
//! is not one. Every refusal names the scene key (and its flag), the value and the limit.

use crate::SimError;

/// Memory one grain of a shear run may be given, in bytes: four times the state's peak resident
/// size per grain, so that a checkpoint's JSON text fits beside it with the allocator's slack
/// (the figures: benches/RESULTS.md, "The limits' figures").
pub const BYTES_PER_GRAIN: u64 = 4096;

/// Memory assumed free where the machine does not say (`/proc/meminfo` unreadable): 4 GiB.
pub const ASSUMED_MEMORY: u64 = 4 << 30;

/// The fewest steps a block may have: a block takes [`SAMPLES_PER_BLOCK`] samples of the
/// stress, at most one a step.
pub const MIN_STEPS_PER_BLOCK: u64 = SAMPLES_PER_BLOCK;

/// Samples of the stress a block of a shear run takes.
pub const SAMPLES_PER_BLOCK: u64 = 50;

/// The least strain a block may span. The block error treats block means as independent; a
/// contact lasts while its grains slide past each other by a fraction of a diameter, a strain
/// of order 0.1, so blocks shorter than that are correlated and their scatter understates the
/// error. This is an estimate, not a measured correlation strain (issue 19's replica errors
/// will test it): a necessary bound, not a sufficient one.
pub const MIN_BLOCK_STRAIN: f64 = 0.1;

/// The default step budget of a run (`max_steps`, `--max-steps`): 1e8 steps, about ten times
/// what the slowest point of the full reproduction can take (I = 0.001 over the settling
/// stage's longest strain). A run that could take more is refused before it starts, with its
/// estimate and the flag that allows more.
pub const DEFAULT_MAX_STEPS: u64 = 100_000_000;

/// The fewest seconds between checkpoints: a checkpoint writes the whole state, and written
/// every step it made a run of 50 grains 56 times longer (issue 18's measurement).
pub const MIN_CHECKPOINT_SECONDS: f64 = 1.0;

/// A number as a person reads it: plain between 1e-4 and 1e6, in exponent form outside (so
/// that 5e-324 is not three hundred zeros).
pub fn show(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-4..1e6).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// Memory this machine has available, in bytes (`MemAvailable` of `/proc/meminfo`, or
/// [`ASSUMED_MEMORY`] where that cannot be read).
pub fn available_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find_map(|line| line.strip_prefix("MemAvailable:"))
                .and_then(|rest| {
                    rest.trim()
                        .trim_end_matches("kB")
                        .trim()
                        .parse::<u64>()
                        .ok()
                })
        })
        .map_or(ASSUMED_MEMORY, |kib| kib.saturating_mul(1024))
}

/// Refuse a grain count whose run would need more memory than `available` bytes.
pub fn check_particles(particles: usize, available: u64) -> Result<(), SimError> {
    let needed = (particles as u64).saturating_mul(BYTES_PER_GRAIN);
    if needed > available {
        return Err(SimError::Invalid(format!(
            "particles = {particles} (--particles) needs about {:.3} GiB ({BYTES_PER_GRAIN} bytes \
             a grain), more than the {:.3} GiB this machine has available: at most {} grains",
            needed as f64 / (1u64 << 30) as f64,
            available as f64 / (1u64 << 30) as f64,
            available / BYTES_PER_GRAIN
        )));
    }
    Ok(())
}

/// Refuse a run that could take more than `budget` steps: `steps` is its estimate, `what` says
/// how it was made.
pub fn check_steps(steps: f64, budget: u64, what: &str) -> Result<(), SimError> {
    if !(steps.is_finite() && steps <= budget as f64) {
        return Err(SimError::Invalid(format!(
            "the run could take {steps:.3e} steps ({what}), over its budget of max_steps = \
             {budget} (--max-steps): raise the budget, or lower what the steps grow with"
        )));
    }
    Ok(())
}

/// Refuse blocks too short for their error to mean anything: each must span
/// [`MIN_BLOCK_STRAIN`] and [`MIN_STEPS_PER_BLOCK`] steps (`steps_per_strain` at the run's
/// shear rate and time step, which `rate` names).
pub fn check_blocks(
    strain: f64,
    blocks: usize,
    steps_per_strain: f64,
    rate: &str,
) -> Result<(), SimError> {
    if blocks < 2 {
        return Err(SimError::Invalid(format!(
            "blocks = {blocks} (--blocks): at least 2 are needed for a block error"
        )));
    }
    let per_block = strain / blocks as f64;
    if per_block.is_nan() || per_block < MIN_BLOCK_STRAIN {
        return Err(SimError::Invalid(format!(
            "strain = {} (--strain) over blocks = {blocks} gives blocks of strain {}, under \
             the least at which a block error means something, {MIN_BLOCK_STRAIN}: ask for at \
             least strain = {}",
            show(strain),
            show(per_block),
            MIN_BLOCK_STRAIN * blocks as f64
        )));
    }
    let steps = per_block * steps_per_strain;
    if steps.is_nan() || steps < MIN_STEPS_PER_BLOCK as f64 {
        return Err(SimError::Invalid(format!(
            "blocks of strain {per_block:.3e} take {steps:.3e} steps at {rate}, under the \
             {MIN_STEPS_PER_BLOCK} samples a block takes: a longer strain (--strain), a \
             smaller time step (--dt-fraction) or a slower shear (--inertial)"
        )));
    }
    Ok(())
}

/// Refuse a checkpoint interval that would make the run spend its time writing.
pub fn check_checkpoint_every(seconds: f64) -> Result<(), SimError> {
    if !(seconds.is_finite() && seconds >= MIN_CHECKPOINT_SECONDS) {
        return Err(SimError::Invalid(format!(
            "--checkpoint-every {seconds}: at least {MIN_CHECKPOINT_SECONDS} s between \
             checkpoints (each writes the whole state)"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn particles_are_bounded_by_memory() {
        assert!(check_particles(1000, 1 << 30).is_ok());
        let message = check_particles(usize::MAX, 1 << 30)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("particles = 18446744073709551615"),
            "{message}"
        );
        assert!(message.contains("at most 262144 grains"), "{message}");
    }

    #[test]
    fn blocks_must_be_long_enough() {
        assert!(check_blocks(2.0, 5, 1e4, "").is_ok());
        for (strain, blocks, key) in [
            (1e-9, 5, "strain = 1e-9 (--strain)"),
            (5e-324, 2, "strain = 5e-324 (--strain)"),
            (2.0, 1, "blocks = 1"),
            (f64::NAN, 5, "strain = NaN"),
        ] {
            let message = check_blocks(strain, blocks, 1e4, "")
                .unwrap_err()
                .to_string();
            assert!(message.contains(key), "{message}");
        }
        assert!(check_blocks(2.0, 5, 10.0, "").is_err());
    }

    #[test]
    fn step_budget() {
        assert!(check_steps(1e6, DEFAULT_MAX_STEPS, "").is_ok());
        let message = check_steps(1e12, DEFAULT_MAX_STEPS, "x").unwrap_err();
        assert!(message.to_string().contains("--max-steps"), "{message}");
        assert!(check_steps(f64::INFINITY, DEFAULT_MAX_STEPS, "").is_err());
    }
}
