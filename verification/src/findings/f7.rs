//! Finding 7: after a step in I between rough walls, Eq. 6 tracks Eq. 7 in the middle layer,
//! beta rises and decays, and mu_t stays negligible.

use super::Claim;
use crate::Error;
use crate::plan::Data;
use crate::transient::TransientReport;
use serde::Serialize;

/// The largest `|mu_t|` over the second half of the transient's record.
pub fn late_mu_t(report: &TransientReport) -> f64 {
    let half = report.windows.len() / 2;
    report.windows[half..]
        .iter()
        .map(|w| w.mu_t.abs())
        .fold(0.0, f64::max)
}

/// Finding 7, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Eq. 6 tracks Eq. 7 ([`TransientReport::tracks`]).
    pub tracks: bool,
    /// The Eq. 10 fit of beta converged with a positive peak (95% interval) at a time inside
    /// the first half of the record.
    pub beta_rises_and_decays: bool,
    /// [`late_mu_t`].
    pub late_mu_t: f64,
    /// Eq. 7's own scatter.
    pub eq7_scatter: f64,
}

impl Verdict {
    /// `mu_t` over the second half of the record below the scatter of Eq. 7.
    pub fn mu_t_negligible(&self) -> bool {
        self.late_mu_t < self.eq7_scatter
    }

    /// The claims. That `mu_t` is negligible is reported, not asserted: its bound, Eq. 7's own
    /// scatter between windows, shrinks with the layer's grains, so at the suite's 800 grains it
    /// holds by the noise alone, while at 10,000 grains the late `mu_t` lies above it
    /// (verification/results/paper/README.md, finding 7).
    pub fn claims(&self) -> Vec<Claim> {
        vec![
            Claim::asserted(
                "Eq. 6 tracks Eq. 7: mean difference within the 99% Student-t bound",
                self.tracks,
            ),
            Claim::asserted(
                "beta rises and decays: Eq. 10 peak positive, inside the first half",
                self.beta_rises_and_decays,
            ),
            Claim::reported(
                "mu_t over the second half below Eq. 7's scatter",
                self.mu_t_negligible(),
            ),
        ]
    }
}

/// Judge finding 7 on the transient of `data`.
pub fn check(data: &Data) -> Result<Verdict, Error> {
    let report = &data.transient;
    let end = report.windows.last().map_or(0.0, |w| w.time);
    let beta_rises_and_decays = report
        .beta_fit
        .as_ref()
        .is_some_and(|beta| beta.parameters[0].lower > 0.0 && beta.parameters[1].value < 0.5 * end);
    Ok(Verdict {
        tracks: report.tracks(),
        beta_rises_and_decays,
        late_mu_t: late_mu_t(report),
        eq7_scatter: report.eq7_scatter,
    })
}
