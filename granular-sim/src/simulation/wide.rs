//! The step's hot loops built twice: portable (the target's baseline, SSE2 on x86-64) and, on
//! x86-64, for the CPUs that have AVX2 and FMA (x86-64-v3: three-operand instructions and 16
//! registers of four doubles), chosen at run time. What is built twice is each [`Work`]: the
//! pair loop's part and a chunk of each pass over the grains (the drift, the tracking, the
//! second kick). Both builds are the same source and the same IEEE arithmetic in the same
//! order: Rust never fuses a multiply and an add it was not asked to fuse, so the wide build
//! gives the portable build's bits (tested: `golden.rs`).
//!
//! This is granular-sim's one `unsafe` call: a function compiled for features the baseline lacks
//! may be called only where the CPU has them, which [`available`] checks first.
//! `GRANULAR_PORTABLE=1` in the environment keeps the portable build on any CPU. The crate's own
//! unit tests build the portable loops alone (a shorter test build; the same bits): the engine's
//! integration tests run both.

/// Whether the loops run in their wide build: on x86-64 CPUs with every feature it is compiled
/// for, unless `GRANULAR_PORTABLE` is set to anything but `0` (detected once a process).
pub(super) fn available() -> bool {
    static WIDE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *WIDE.get_or_init(|| {
        let portable = std::env::var("GRANULAR_PORTABLE").is_ok_and(|v| v != "0");
        !portable && detected()
    })
}

#[cfg(all(target_arch = "x86_64", not(test)))]
fn detected() -> bool {
    std::is_x86_feature_detected!("avx")
        && std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("fma")
        && std::is_x86_feature_detected!("bmi1")
        && std::is_x86_feature_detected!("bmi2")
        && std::is_x86_feature_detected!("lzcnt")
        && std::is_x86_feature_detected!("popcnt")
}

#[cfg(not(all(target_arch = "x86_64", not(test))))]
fn detected() -> bool {
    false
}

/// The name of the build the loops run in here (`x86-64-v3` or `portable`), as `granular
/// bench` reports it.
pub(super) fn build_name(wide: bool) -> &'static str {
    if wide && available() {
        "x86-64-v3"
    } else {
        "portable"
    }
}

/// Work that runs in either build ([`run`]): the pair loop's part, a chunk of a pass over the
/// grains. Its `run` is `#[inline(always)]`, so that the wide function, which calls it directly,
/// compiles it whole with its features (a call through a closure or a function's `Fn` is not
/// inlined there: measured, no wide code).
pub(super) trait Work {
    /// What the work gives back.
    type Output;
    /// Do the work.
    fn run(self) -> Self::Output;
}

/// `work` in the wide build where `wide` asks for it and [`available`] holds, else in the
/// portable one.
#[inline(always)]
#[cfg_attr(test, allow(unused_variables))]
pub(super) fn run<W: Work>(wide: bool, work: W) -> W::Output {
    #[cfg(all(target_arch = "x86_64", not(test)))]
    if wide && available() {
        // SAFETY: `available` found every feature `run_wide` is compiled for on this CPU; the
        // function itself is safe Rust.
        #[allow(unsafe_code)]
        return unsafe { run_wide(work) };
    }
    work.run()
}

/// `work` compiled for the wide features (those [`detected`] checks).
#[cfg(all(target_arch = "x86_64", not(test)))]
#[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
fn run_wide<W: Work>(work: W) -> W::Output {
    work.run()
}
