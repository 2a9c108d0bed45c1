//! The neighbour list and the contact histories kept in its pair order.

use super::*;

/// Each pair's constants ([`PairConstants::of`] its grains' masses and radii) in the neighbour
/// list's pair order, for the build they were computed at: masses and radii do not change
/// during a run, so a contact takes them from here instead of dividing for them.
#[derive(Debug, Clone, Default)]
pub(super) struct PairTable {
    /// The build, pair count and free grains the constants are for.
    of: Option<(u64, usize, usize)>,
    pub(super) constants: Vec<PairConstants>,
}

impl PairTable {
    /// The constants of `list`'s pairs of the `packed` grains (the first `free` of them free),
    /// computed again unless they are of this build already.
    pub(super) fn refresh(&mut self, list: &NeighborList, packed: &[PairGrain], free: usize) {
        let key = (list.builds, list.pairs.len(), free);
        if self.of == Some(key) {
            return;
        }
        self.constants.clear();
        self.constants
            .par_extend(list.pairs.par_iter().map(|&(i, j)| {
                let (gi, gj) = (&packed[i as usize], &packed[j as usize]);
                PairConstants::of(
                    &gi.rate_body(NO_SHIFT, NO_SHIFT),
                    &gj.rate_body(NO_SHIFT, NO_SHIFT),
                )
            }));
        self.of = Some(key);
    }
}

impl Simulation {
    /// The pairs' images and the grains' wraps found again where a checkpoint did not keep
    /// them (nothing to do when it did).
    pub(super) fn restore_images(&mut self) -> Result<(), SimError> {
        self.neighbors
            .restore_images(&self.cell, &self.grains)
            .map_err(SimError::Invalid)?;
        if !self.neighbors.engagement_known() {
            self.kernel.mark_engaged(self.neighbors.images_mut());
            self.neighbors.know_engagement();
        }
        Ok(())
    }

    /// Carry the histories over a neighbour-list rebuild, keyed by the pair.
    /// The grains wrapped since the last build are packed again where they are (the build
    /// forgets their wraps).
    pub(super) fn rebuild_neighbors(&mut self) {
        let crossed: Vec<usize> = (self.neighbors.crossings().iter().enumerate())
            .filter(|(_, c)| **c != NO_CROSSING)
            .map(|(i, _)| i)
            .collect();
        let old = std::mem::take(&mut self.neighbors.pairs);
        self.neighbors.rebuild(&self.cell, &self.grains);
        let free = self.free() as u32;
        // Wall grains do not act on each other (pairs are (i, j) with i < j, walls last).
        self.neighbors.retain_pairs(|&(i, _)| i < free);
        self.kernel.carry_over(&old, &self.neighbors.pairs);
        self.kernel.mark_engaged(self.neighbors.images_mut());
        self.neighbors.know_engagement();
        if self.pair_grains.len() == self.grains.len() {
            for i in crossed {
                self.repack(i);
            }
        }
    }

    /// The history of pair `(i, j)` (`i < j`, the current numbering: [`Grains::index_of`] finds
    /// a grain by its identifier), seen from `i`, when the pair is in the neighbour list and
    /// `H` is its law's history type (`TangentialModel::History`).
    pub fn history<H: Copy + 'static>(&self, i: u32, j: u32) -> Option<H> {
        let k = self.neighbors.pairs.binary_search(&(i, j)).ok()?;
        self.kernel.history(k)?.downcast_ref::<H>().copied()
    }

    /// Rebuild the neighbour list now, carrying the histories over.
    pub fn force_rebuild(&mut self) {
        self.form_contact_sums();
        self.rebuild_neighbors();
    }

    /// Pairs in the neighbour list.
    pub fn neighbor_pairs(&self) -> usize {
        self.neighbors.pairs.len()
    }

    /// Forget every contact history (the tangential springs restart from zero).
    pub fn clear_histories(&mut self) {
        self.kernel.clear_histories();
        self.kernel.mark_engaged(self.neighbors.images_mut());
    }

    /// The neighbour-list skin.
    pub fn skin(&self) -> f64 {
        self.neighbors.skin
    }

    /// Change the neighbour-list skin; the list is rebuilt at once, histories carried over.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), SimError> {
        granular_core::positive("skin", skin)?;
        self.neighbors.skin = skin;
        self.form_contact_sums();
        self.rebuild_neighbors();
        Ok(())
    }

    /// Number of neighbour-list builds so far.
    pub fn neighbor_builds(&self) -> u64 {
        self.neighbors.builds
    }
}

#[cfg(test)]
mod tests {
    use crate::presets::Preset;
    use crate::simulation::Simulation;
    use crate::state::packing::{Random, bidisperse, random_loose};
    use granular_core::Vector;

    /// Whether every pair whose history is not at rest (as the histories say afresh) has its
    /// `ENGAGED` bit, and the codes are the same but for those bits.
    fn engagement_holds(sim: &Simulation) -> bool {
        let mut fresh = sim.neighbors.images().to_vec();
        sim.kernel.mark_engaged(&mut fresh);
        fresh
            .iter()
            .zip(sim.neighbors.images())
            .all(|(&exact, &kept)| {
                exact & !super::ENGAGED == kept & !super::ENGAGED && (exact & !kept) == 0
            })
    }

    /// The pairs' `ENGAGED` bits mark every history not at rest through contacts that close and
    /// open, rebuilds, a renumbering, a clear and a checkpoint's round trip (there the bits are
    /// found again), and some pairs are engaged and some not.
    #[test]
    fn engaged_bits_follow_the_histories() {
        let law = Preset::named("ds1").unwrap().law().unwrap();
        let (mut cell, mut grains) = random_loose(&bidisperse(400, 1.0, 1.2), 1.0, 0.3, 3).unwrap();
        let mut random = Random::new(9);
        cell.shear_rate = 0.5;
        for i in 0..grains.len() {
            let v = Vector::new(random.uniform() - 0.5, random.uniform() - 0.5, 0.1);
            grains.velocity[i] = v * 4.0 + cell.streaming_velocity(grains.position[i].y);
        }
        let mut sim = Simulation::new(law, cell, grains, 2e-4, 0.1).unwrap();
        let builds = sim.neighbor_builds();
        for step in 0..600 {
            sim.step().unwrap();
            assert!(engagement_holds(&sim), "step {step}");
            if step == 300 {
                sim.sort_grains();
                assert!(engagement_holds(&sim), "after the sort");
            }
        }
        assert!(
            sim.neighbor_builds() > builds + 2,
            "{} builds",
            sim.neighbor_builds()
        );
        let engaged = sim
            .neighbors
            .images()
            .iter()
            .filter(|&&c| c & super::ENGAGED != 0);
        let count = engaged.count();
        assert!(
            count > 10 && count < sim.neighbor_pairs(),
            "{count} engaged"
        );
        let text = serde_json::to_string(&sim).unwrap();
        let mut read: Simulation = serde_json::from_str(&text).unwrap();
        assert!(!read.neighbors.engagement_known());
        read.step().unwrap();
        sim.step().unwrap();
        assert!(engagement_holds(&read));
        assert!(read.grains() == sim.grains(), "the read run differs");
        sim.clear_histories();
        assert!(engagement_holds(&sim), "after the clear");
    }
}
