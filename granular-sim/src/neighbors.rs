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
//!
//! Each pair's image is fixed at the build (its [`image_code`]): between builds the pair loop
//! tests the grains where they would be had they not been wrapped (their positions moved by the
//! [`NeighborList::crossings`] of their wraps since the build), so that it takes no minimum
//! image. That holds while no second image of a grain can come within contact of another, which
//! a cell at least twice the search distance wide in each direction ensures; a smaller cell
//! rebuilds the list every step.

use crate::state::cell::{Crossings, IMAGE_CODES, NO_CROSSING, ShearCell, image_code};
use crate::state::grains::Grains;
use granular_core::Vector;
use rayon::prelude::*;

/// The bit of a pair's image code set wherever its history may not be at rest (on every pair
/// whose history is not, `TangentialModel::at_rest`; the pair loop sets it on every contact):
/// the pair test reads it instead of the history, so that a pair apart and unmarked costs no
/// history read. Kept so wherever a history changes (the pair loop, the carry-over of a build,
/// a clear), and found again from the histories after a checkpoint is read.
pub const ENGAGED: u8 = 0x80;

/// The most cell lengths a grain's wraps since the build may add up to along an axis (a
/// checkpoint that says more is refused): grains move less than the skin between builds.
pub const MAX_CROSSINGS: i32 = 1 << 20;

/// A Verlet list of pairs `(i, j)`, `i < j`, in increasing order (deterministic).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighborList {
    /// The pairs.
    pub pairs: Vec<(u32, u32)>,
    /// Each pair's image of its second grain at the build ([`image_code`]), in pair order,
    /// with [`ENGAGED`] set where the pair's history may not be at rest (absent from checkpoints
    /// written before they were kept: found again on reading).
    #[serde(default)]
    images: Vec<u8>,
    /// Whether the codes' [`ENGAGED`] bits mark every history not at rest (found again after a
    /// read: a checkpoint's bits are not trusted).
    #[serde(skip)]
    engagement_known: bool,
    /// Each grain's wraps since the build: the cell lengths the wraps took it back by, so that
    /// its unwrapped position is its position moved by their translation (absent from
    /// checkpoints written before they were kept: none).
    #[serde(default)]
    crossings: Vec<Crossings>,
    /// Whether the next step must rebuild whatever the displacements (the Lees-Edwards offset
    /// wrapped, which moves the images the pairs took).
    #[serde(skip)]
    due: bool,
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
    /// displacement of a grain since the build, or a pair's fixed image may no longer be the
    /// one in contact (a rebuild is due, or `cell` is less than twice the search distance wide).
    pub fn stale_given(&self, largest_squared_displacement: f64, cell: &ShearCell) -> bool {
        self.due
            || cell.length.min() < 2.0 * self.reach
            || 2.0 * largest_squared_displacement.sqrt() + self.reach * (self.sheared + self.strain)
                > self.skin
    }

    /// Rebuild at the next step whatever the displacements.
    pub fn make_due(&mut self) {
        self.due = true;
    }

    /// Each pair's image code ([`image_code`], with [`ENGAGED`]), in pair order.
    pub fn images(&self) -> &[u8] {
        &self.images
    }

    /// The codes, for the histories' bookkeeping to set [`ENGAGED`] in.
    pub fn images_mut(&mut self) -> &mut [u8] {
        &mut self.images
    }

    /// The pairs, and their codes for the pair loop to set [`ENGAGED`] in.
    pub fn pairs_and_images_mut(&mut self) -> (&[(u32, u32)], &mut [u8]) {
        (&self.pairs, &mut self.images)
    }

    /// Whether the codes' [`ENGAGED`] bits mark every history not at rest
    /// ([`NeighborList::know_engagement`]).
    pub fn engagement_known(&self) -> bool {
        self.engagement_known
    }

    /// The codes' [`ENGAGED`] bits mark every history not at rest (set after they were found).
    pub fn know_engagement(&mut self) {
        self.engagement_known = true;
    }

    /// Each grain's wraps since the build.
    pub fn crossings(&self) -> &[Crossings] {
        &self.crossings
    }

    /// The displacements and wraps since the build, for the drift to add to.
    pub fn tracked_mut(&mut self) -> (&mut [Vector], &mut [Crossings]) {
        (&mut self.displacement, &mut self.crossings)
    }

    /// The wraps of the grains renumbered: grain `k` is the old `order[k]`.
    pub fn permute_crossings(&mut self, order: &[usize]) {
        if self.crossings.len() == order.len() {
            self.crossings = order.iter().map(|&i| self.crossings[i]).collect();
        }
    }

    /// Keep the pairs (and their images) for which `keep` holds.
    pub fn retain_pairs(&mut self, keep: impl Fn(&(u32, u32)) -> bool) {
        let kept: Vec<bool> = self.pairs.iter().map(&keep).collect();
        let mut kept = kept.into_iter();
        self.images.retain(|_| kept.next().unwrap_or(false));
        self.pairs.retain(keep);
    }

    /// Find the images again where a checkpoint did not keep them (older ones), as the build
    /// would have (each pair's minimum image now; no grain wrapped since), and the wraps
    /// likewise; nothing when they are there. Errors name what does not match the pairs or
    /// grains ([`NeighborList::check`]).
    pub fn restore_images(&mut self, cell: &ShearCell, grains: &Grains) -> Result<(), String> {
        let n = grains.len();
        if self.images.len() == self.pairs.len() && self.crossings.len() == n {
            return Ok(());
        }
        if self.images.is_empty() && !self.pairs.is_empty() {
            if let Some(&(i, j)) = self
                .pairs
                .iter()
                .find(|&&(i, j)| i as usize >= n || j as usize >= n)
            {
                return Err(format!(
                    "neighbors.pairs holds ({i}, {j}), beyond the {n} grains"
                ));
            }
            let images = cell.images();
            self.images = self
                .pairs
                .iter()
                .map(|&(i, j)| {
                    image_code(
                        images.image_of(&grains.position[i as usize], &grains.position[j as usize]),
                    )
                })
                .collect();
        }
        if self.crossings.is_empty() {
            self.crossings = vec![NO_CROSSING; n];
        }
        self.check(n)
    }

    /// Whether the images and wraps match the pairs and the `n` grains (or are absent, as in
    /// checkpoints written before they were kept): an error names the field and the counts.
    pub fn check(&self, n: usize) -> Result<(), String> {
        if !self.images.is_empty() && self.images.len() != self.pairs.len() {
            return Err(format!(
                "neighbors.images holds {} codes for {} pairs",
                self.images.len(),
                self.pairs.len()
            ));
        }
        if let Some(k) = self
            .images
            .iter()
            .position(|&c| c & !ENGAGED >= IMAGE_CODES)
        {
            return Err(format!(
                "neighbors.images[{k}] = {}: an image code is below {IMAGE_CODES} (with {ENGAGED} \
                 added where the pair's history is not at rest)",
                self.images[k]
            ));
        }
        if !self.crossings.is_empty() && self.crossings.len() != n {
            return Err(format!(
                "neighbors.crossings holds {} grains' wraps for {n} grains",
                self.crossings.len()
            ));
        }
        // A wrap moves a grain by at most a few cell lengths a step.
        if let Some(k) = self
            .crossings
            .iter()
            .position(|c| c.iter().any(|count| count.abs() > MAX_CROSSINGS))
        {
            return Err(format!(
                "neighbors.crossings[{k}] = {:?}: at most {MAX_CROSSINGS} cell lengths each way",
                self.crossings[k]
            ));
        }
        Ok(())
    }

    /// Rebuild from the current positions.
    pub fn rebuild(&mut self, cell: &ShearCell, grains: &Grains) {
        let n = grains.len();
        let largest = grains.radius.iter().copied().fold(0.0, f64::max);
        self.reach = 2.0 * largest + self.skin;
        self.displacement = vec![Vector::zeros(); n];
        self.crossings = vec![NO_CROSSING; n];
        self.due = false;
        self.engagement_known = false;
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
        let code = |&(i, j): &(u32, u32)| {
            let (xi, xj) = (&grains.position[i as usize], &grains.position[j as usize]);
            image_code(images.image_of(xi, xj))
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
            self.images = pairs.iter().map(code).collect();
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
        self.images = if serial {
            pairs.iter().map(code).collect()
        } else {
            pairs.par_iter().map(code).collect()
        };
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
