//! The grains renumbered in spatial order during a run, so that neighbours stay close in
//! memory as the flow mixes them (LAMMPS's `atom_modify sort`). A renumbering changes no
//! grain's state: each keeps its identifier ([`Grains::id`]), its contacts their histories (a
//! pair whose order the renumbering swaps takes [`TangentialModel::reversed`]). It changes the
//! order of the force sums, and so their rounding, from the sort on; the sorts come at fixed
//! steps of the run, so a run is the same on any number of threads and after a resume.

use super::*;
use crate::state::packing::spatial_permutation;

/// Steps between renumberings where the simulation sorts by default (LAMMPS's default too).
pub const SORT_INTERVAL: u64 = 1000;

/// The simulations that sort by default: from this many grains, where the state outgrows the
/// caches and a mixed order costs the step its memory's latency (measured in
/// `benches/RESULTS.md`, "The grains renumbered in spatial order"). Smaller ones
/// keep the order they were made in, and their arithmetic: the states their runs leave ran no
/// faster sorted.
pub const SORT_FROM_GRAINS: usize = 16_384;

/// When the grains are renumbered: the interval, and the step of the last sort.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct Sorting {
    /// Steps between sorts (0: never); `None`: [`SORT_INTERVAL`] from [`SORT_FROM_GRAINS`]
    /// grains, never below.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    interval: Option<u64>,
    /// The step count at the last sort (0 before the first).
    #[serde(default)]
    last: u64,
    /// Sorts so far.
    #[serde(default)]
    count: u64,
}

impl Sorting {
    /// Whether a checkpoint needs to say anything (it leaves the default out).
    pub(super) fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

impl Simulation {
    /// Steps between renumberings of the grains in spatial order (0: never): the one set by
    /// [`Simulation::set_sort_interval`], else [`SORT_INTERVAL`] from [`SORT_FROM_GRAINS`]
    /// grains and never below. A sort happens at the first neighbour-list rebuild at least this
    /// many steps after the last one.
    pub fn sort_interval(&self) -> u64 {
        self.sorting
            .interval
            .unwrap_or(if self.grains.len() >= SORT_FROM_GRAINS {
                SORT_INTERVAL
            } else {
                0
            })
    }

    /// Renumber the grains every `steps` steps (0: never), or by the default rule (`None`).
    pub fn set_sort_interval(&mut self, steps: Option<u64>) {
        self.sorting.interval = steps;
    }

    /// Renumberings so far.
    pub fn sorts(&self) -> u64 {
        self.sorting.count
    }

    /// Whether the step's rebuild renumbers the grains first.
    pub(super) fn sort_due(&self) -> bool {
        let interval = self.sort_interval();
        interval > 0 && self.steps.saturating_sub(self.sorting.last) >= interval
    }

    /// Renumber the flowing grains in spatial order now (the walls' grains keep their places
    /// after them) and rebuild the neighbour list, every history carried over to its pair's
    /// new numbering. Every per-grain array follows; each grain keeps its identifier
    /// ([`Grains::id_of`]). The last evaluation's contact records are dropped (they name the
    /// old numbering).
    pub fn sort_grains(&mut self) {
        self.form_contact_sums();
        let (n, free) = (self.grains.len(), self.free());
        // Bins two large diameters wide, as the packings are ordered (`prepare`): bins of one
        // or four ran the step no faster (`benches/RESULTS.md`).
        let width = 4.0 * self.grains.radius.iter().copied().fold(0.0, f64::max);
        let mut order = spatial_permutation(&self.cell, &self.grains.position[..free], width);
        order.extend(free..n);
        if self.grains.id.is_empty() {
            self.grains.id = (0..n as u32).collect();
        }
        self.grains = self.grains.permuted(&order);
        let permute =
            |values: &mut Vec<Vector>| *values = order.iter().map(|&i| values[i]).collect();
        permute(&mut self.force);
        permute(&mut self.torque);
        self.contact_counts = order.iter().map(|&i| self.contact_counts[i]).collect();
        if self.pair_grains.len() == n {
            self.pair_grains = order.iter().map(|&i| self.pair_grains[i]).collect();
        }
        self.neighbors.permute_crossings(&order);
        let mut renumbered = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            renumbered[old] = new as u32;
        }
        self.kernel.renumber(&mut self.neighbors.pairs, &renumbered);
        self.rebuild_neighbors();
        self.recorded_at = None;
        self.sorting.last = self.steps;
        self.sorting.count += 1;
    }
}
