//! The pair loop's part built twice: portable (the target's baseline, SSE2 on x86-64) and, on
//! x86-64, for the CPUs that have AVX2 and FMA (x86-64-v3: three-operand instructions and 16
//! registers of four doubles), chosen at run time. Both builds are the same source and the same
//! IEEE arithmetic in the same order: Rust never fuses a multiply and an add it was not asked to
//! fuse, so the wide build gives the portable build's bits (tested: `golden.rs`).
//!
//! This is granular-sim's one `unsafe` call: a function compiled for features the baseline lacks
//! may be called only where the CPU has them, which [`available`] checks first.
//! `GRANULAR_PORTABLE=1` in the environment keeps the portable build on any CPU.

use super::pair_loop::{Laws, PairPass, PartWork, evaluate_part};
use crate::law_choice::{Damping, Normal, Tangential};

/// Whether the part runs in its wide build: on x86-64 CPUs with every feature it is compiled
/// for, unless `GRANULAR_PORTABLE` is set to anything but `0` (detected once a process).
pub(super) fn available() -> bool {
    static WIDE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *WIDE.get_or_init(|| {
        let portable = std::env::var("GRANULAR_PORTABLE").is_ok_and(|v| v != "0");
        !portable && detected()
    })
}

#[cfg(target_arch = "x86_64")]
fn detected() -> bool {
    std::is_x86_feature_detected!("avx")
        && std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("fma")
        && std::is_x86_feature_detected!("bmi1")
        && std::is_x86_feature_detected!("bmi2")
        && std::is_x86_feature_detected!("lzcnt")
        && std::is_x86_feature_detected!("popcnt")
}

#[cfg(not(target_arch = "x86_64"))]
fn detected() -> bool {
    false
}

/// The name of the build the pair loop runs in here (`x86-64-v3` or `portable`), as `granular
/// bench` reports it.
pub(super) fn build_name(wide: bool) -> &'static str {
    if wide && available() {
        "x86-64-v3"
    } else {
        "portable"
    }
}

/// One part of the pair loop ([`evaluate_part`]) in the wide build where `pass.wide` asks for
/// it and [`available`] holds, else in the portable one.
#[inline(always)]
pub(super) fn evaluate_part_in<N: Normal, D: Damping, T: Tangential>(
    pass: &PairPass<'_>,
    laws: Laws<'_, N, D, T>,
    work: &mut PartWork<'_, T::History>,
) {
    #[cfg(target_arch = "x86_64")]
    if pass.wide && available() {
        // SAFETY: `available` found every feature `evaluate_part_wide` is compiled for on this
        // CPU; the function itself is safe Rust.
        #[allow(unsafe_code)]
        unsafe {
            evaluate_part_wide(pass, laws, work)
        };
        return;
    }
    evaluate_part(pass, laws, work);
}

/// [`evaluate_part`] compiled for the wide features (those [`detected`] checks). It calls the
/// part directly: LLVM inlines an `#[inline(always)]` function into a caller with more features,
/// but not a call through a closure or a function pointer's `Fn` (measured: no wide code).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
fn evaluate_part_wide<N: Normal, D: Damping, T: Tangential>(
    pass: &PairPass<'_>,
    laws: Laws<'_, N, D, T>,
    work: &mut PartWork<'_, T::History>,
) {
    evaluate_part(pass, laws, work);
}
