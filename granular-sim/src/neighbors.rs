//! Neighbour search: a cell list builds a Verlet list of pairs within `R_i + R_j + skin`, rebuilt
//! only when grains may have moved far enough to bring a new pair into contact. Cost linear in N.
//!
//! With Lees-Edwards images, the row of bins across the y boundary is searched around `x - offset`
//! (the image slides), and the rebuild criterion uses displacements relative to the mean flow plus
//! the shear of pairs by the flow itself and the affine strain of the pressure control: rebuild
//! when `2 max |d_i| + r_max integral |gammadot| dt + r_max |epsilon| > skin`,
//! with `d_i` the displacement of grain i relative to the mean flow since the last build
//! (Lees-Edwards streaming velocity, or the linear profile between rough walls) and `r_max` the
//! largest search distance.

use crate::state::cell::ShearCell;
use crate::state::grains::Grains;
use granular_core::Vector;
use rayon::prelude::*;

/// A Verlet list of pairs `(i, j)`, `i < j`, in increasing order (deterministic).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighborList {
    /// The pairs.
    pub pairs: Vec<(u32, u32)>,
    /// Skin distance.
    pub skin: f64,
    /// Displacement of each grain relative to the mean flow since the build.
    displacement: Vec<Vector>,
    /// Shear strain of the mean flow since the build, `integral |gammadot| dt`.
    sheared: f64,
    /// Magnitude of the affine strain applied since the build (pressure control).
    strain: f64,
    /// Largest search distance `2 R_max + skin`.
    reach: f64,
    /// Number of builds so far.
    pub builds: u64,
}

impl NeighborList {
    /// Build the list for `grains` in `cell` with `skin`.
    pub fn build(cell: &ShearCell, grains: &Grains, skin: f64) -> Self {
        let mut list = Self {
            skin,
            ..Self::default()
        };
        list.rebuild(cell, grains);
        list
    }

    /// The displacement of each grain relative to the mean flow since the build, for the step
    /// to add `(v - u(y)) dt` to (the caller then reports the shear of the step with
    /// [`NeighborList::record_shear`]).
    pub fn displacements_mut(&mut self) -> &mut [Vector] {
        &mut self.displacement
    }

    /// How many grains the displacements are kept for (as many as the grains, unless read
    /// from a damaged file).
    pub fn displacement_count(&self) -> usize {
        self.displacement.len()
    }

    /// Record one step of length `dt` of a mean flow with shear rate `shear_rate`.
    pub fn record_shear(&mut self, shear_rate: f64, dt: f64) {
        self.sheared += shear_rate.abs() * dt;
    }

    /// Record an affine strain of the cell (pairs within the search distance move apart or
    /// together by at most `reach |strain|`).
    pub fn strain(&mut self, strain: f64) {
        self.strain += strain.abs();
    }

    /// Whether a pair not in the list may have come within contact, given the largest squared
    /// displacement of a grain since the build.
    pub fn stale_given(&self, largest_squared_displacement: f64) -> bool {
        2.0 * largest_squared_displacement.sqrt() + self.reach * (self.sheared + self.strain)
            > self.skin
    }

    /// Rebuild from the current positions.
    pub fn rebuild(&mut self, cell: &ShearCell, grains: &Grains) {
        let n = grains.len();
        let largest = grains.radius.iter().copied().fold(0.0, f64::max);
        self.reach = 2.0 * largest + self.skin;
        self.displacement = vec![Vector::zeros(); n];
        self.sheared = 0.0;
        self.strain = 0.0;
        self.builds += 1;
        let mut bins: [usize; 3] =
            [0, 1, 2].map(|a| ((cell.length[a] / self.reach).floor() as usize).max(1));
        // At most a few bins a grain: wider bins find the same pairs (each at least `reach`
        // wide), and a cell far larger than its grains cannot ask for more bins than memory.
        while bins.iter().map(|&b| b as f64).product::<f64>() > (8 * n + 27) as f64 {
            let widest = (0..3).max_by_key(|&a| bins[a]).unwrap_or(0);
            bins[widest] = (bins[widest] / 2).max(1);
        }
        let images = cell.images();
        let within = |i: usize, j: usize| {
            let (d, _, _) = images.minimum_image(&grains.position[i], &grains.position[j]);
            d.norm() < grains.radius[i] + grains.radius[j] + self.skin
        };
        let mut pairs = Vec::new();
        if bins.iter().any(|&b| b < 3) {
            for i in 0..n {
                for j in i + 1..n {
                    if within(i, j) {
                        pairs.push((i as u32, j as u32));
                    }
                }
            }
            self.pairs = pairs;
            return;
        }
        let width: [f64; 3] = [0, 1, 2].map(|a| cell.length[a] / bins[a] as f64);
        let bin_along = |a: usize, x: f64| {
            ((x / width[a]).floor() as isize).rem_euclid(bins[a] as isize) as usize
        };
        let flat = |b: [usize; 3]| (b[0] * bins[1] + b[1]) * bins[2] + b[2];
        let bin_of = |p: &Vector| flat([bin_along(0, p.x), bin_along(1, p.y), bin_along(2, p.z)]);
        // The grains of each bin, in grain order: a counting sort into one flat array.
        let bin_count = bins[0] * bins[1] * bins[2];
        // Grains by fixed chunks (tasks) in parallel; as few grains as one task are done on the
        // calling thread, where a hand-off to the pool would cost more than it gains.
        const GRAINS_PER_TASK: usize = 512;
        let serial = n <= GRAINS_PER_TASK;
        let home: Vec<usize> = if serial {
            grains.position.iter().map(bin_of).collect()
        } else {
            grains.position.par_iter().map(bin_of).collect()
        };
        let mut start = vec![0usize; bin_count + 1];
        for &b in &home {
            start[b + 1] += 1;
        }
        for b in 0..bin_count {
            start[b + 1] += start[b];
        }
        let mut filled = start.clone();
        let mut members = vec![0u32; n];
        for (i, &b) in home.iter().enumerate() {
            members[filled[b]] = i as u32;
            filled[b] += 1;
        }
        let bin_members = |b: usize| &members[start[b]..start[b + 1]];
        // Each task's pairs in order, the tasks joined in order: the list does not depend on the
        // number of threads.
        let chunk_pairs = |c: usize| {
            let mut pairs = Vec::new();
            let mut candidates = Vec::new();
            for i in c * GRAINS_PER_TASK..((c + 1) * GRAINS_PER_TASK).min(n) {
                let p = &grains.position[i];
                candidates.clear();
                let by = bin_along(1, p.y) as isize;
                let bz = bin_along(2, p.z) as isize;
                for dy in -1..=1isize {
                    let row = by + dy;
                    // Across the y boundary the image row is displaced by the offset.
                    let crossing = row.div_euclid(bins[1] as isize) as f64;
                    let y_bin = row.rem_euclid(bins[1] as isize) as usize;
                    let bx = bin_along(0, p.x - crossing * cell.shear_offset) as isize;
                    for dx in -1..=1isize {
                        let x_bin = (bx + dx).rem_euclid(bins[0] as isize) as usize;
                        for dz in -1..=1isize {
                            let z_bin = (bz + dz).rem_euclid(bins[2] as isize) as usize;
                            candidates.extend(
                                bin_members(flat([x_bin, y_bin, z_bin]))
                                    .iter()
                                    .copied()
                                    .filter(|&j| j as usize > i),
                            );
                        }
                    }
                }
                candidates.sort_unstable();
                candidates.dedup();
                pairs.extend(
                    candidates
                        .iter()
                        .filter(|&&j| within(i, j as usize))
                        .map(|&j| (i as u32, j)),
                );
            }
            pairs
        };
        let tasks = 0..n.div_ceil(GRAINS_PER_TASK);
        let chunks: Vec<Vec<(u32, u32)>> = if serial {
            tasks.map(chunk_pairs).collect()
        } else {
            tasks.into_par_iter().map(chunk_pairs).collect()
        };
        pairs.reserve(chunks.iter().map(Vec::len).sum());
        for chunk in chunks {
            pairs.extend(chunk);
        }
        self.pairs = pairs;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::packing::{bidisperse, random_loose};

    /// The cell list finds exactly the pairs an all-pairs search finds, with and without a
    /// Lees-Edwards offset.
    #[test]
    fn cell_list_matches_all_pairs() {
        let diameters = bidisperse(800, 1.0, 1.2);
        let (mut cell, grains) = random_loose(&diameters, 1.0, 0.3, 3).unwrap();
        for offset in [0.0_f64, 0.37, 2.9, 5.5] {
            cell.shear_offset = offset.rem_euclid(cell.length.x);
            let list = NeighborList::build(&cell, &grains, 0.3);
            let mut brute = Vec::new();
            for i in 0..grains.len() {
                for j in i + 1..grains.len() {
                    let (d, _, _) = cell.minimum_image(&grains.position[i], &grains.position[j]);
                    if d.norm() < grains.radius[i] + grains.radius[j] + 0.3 {
                        brute.push((i as u32, j as u32));
                    }
                }
            }
            assert!(!brute.is_empty());
            assert_eq!(list.pairs, brute, "offset {offset}");
        }
    }
}
