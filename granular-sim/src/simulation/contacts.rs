//! The neighbour list and the contact histories kept in its pair order.

use super::*;

impl<N: NormalModel, D: DampingModel, T: TangentialModel> Simulation<N, D, T> {
    /// Carry the histories over a neighbour-list rebuild, keyed by the pair.
    pub(super) fn rebuild_neighbors(&mut self) {
        let mut old: Vec<((u32, u32), T::History)> = std::mem::take(&mut self.neighbors.pairs)
            .into_iter()
            .zip(std::mem::take(&mut self.histories))
            .filter(|(_, h)| *h != T::History::default())
            .collect();
        if !old.is_sorted_by_key(|(p, _)| *p) {
            old.sort_unstable_by_key(|(p, _)| *p);
        }
        self.neighbors.rebuild(&self.cell, &self.grains);
        let free = self.free() as u32;
        // Wall grains do not act on each other (pairs are (i, j) with i < j, walls last).
        self.neighbors.pairs.retain(|&(i, _)| i < free);
        // Both lists are in increasing pair order: carry the histories over by a merge.
        let mut k = 0;
        self.histories = self
            .neighbors
            .pairs
            .iter()
            .map(|pair| {
                while k < old.len() && old[k].0 < *pair {
                    k += 1;
                }
                match old.get(k) {
                    Some((p, h)) if p == pair => *h,
                    _ => T::History::default(),
                }
            })
            .collect();
    }

    /// The history of pair `(i, j)` (`i < j`, the current numbering: [`Grains::index_of`] finds
    /// a grain by its identifier), seen from `i`, when the pair is in the neighbour list.
    pub fn history(&self, i: u32, j: u32) -> Option<T::History> {
        let k = self.neighbors.pairs.binary_search(&(i, j)).ok()?;
        self.histories.get(k).copied()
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
        self.histories
            .iter_mut()
            .for_each(|h| *h = T::History::default());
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
