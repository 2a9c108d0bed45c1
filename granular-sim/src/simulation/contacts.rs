//! The neighbour list and the contact histories kept in its pair order.

use super::*;

impl Simulation {
    /// Carry the histories over a neighbour-list rebuild, keyed by the pair.
    pub(super) fn rebuild_neighbors(&mut self) {
        let old = std::mem::take(&mut self.neighbors.pairs);
        self.neighbors.rebuild(&self.cell, &self.grains);
        let free = self.free() as u32;
        // Wall grains do not act on each other (pairs are (i, j) with i < j, walls last).
        self.neighbors.pairs.retain(|&(i, _)| i < free);
        self.kernel.carry_over(&old, &self.neighbors.pairs);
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
        self.rebuild_neighbors();
    }

    /// Pairs in the neighbour list.
    pub fn neighbor_pairs(&self) -> usize {
        self.neighbors.pairs.len()
    }

    /// Forget every contact history (the tangential springs restart from zero).
    pub fn clear_histories(&mut self) {
        self.kernel.clear_histories();
    }

    /// The neighbour-list skin.
    pub fn skin(&self) -> f64 {
        self.neighbors.skin
    }

    /// Change the neighbour-list skin; the list is rebuilt at once, histories carried over.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), SimError> {
        granular_core::positive("skin", skin)?;
        self.neighbors.skin = skin;
        self.rebuild_neighbors();
        Ok(())
    }

    /// Number of neighbour-list builds so far.
    pub fn neighbor_builds(&self) -> u64 {
        self.neighbors.builds
    }
}
