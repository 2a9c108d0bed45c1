//! The neighbour list and the contact histories kept in its pair order.

use super::*;

impl Simulation {
    /// The pairs' images and the grains' wraps found again where a checkpoint did not keep
    /// them (nothing to do when it did).
    pub(super) fn restore_images(&mut self) -> Result<(), SimError> {
        self.neighbors
            .restore_images(&self.cell, &self.grains)
            .map_err(SimError::Invalid)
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
