//! Checking a simulation that did not come from [`Simulation::new`] (a checkpoint read from a
//! file, edited by hand or cut short): every per-grain array as long as the grains, every pair
//! inside them, every value finite and positive where the physics needs it, and a cell that a
//! neighbour search can bin. A simulation that passes steps without a panic.

use super::Simulation;
use crate::SimError;
use crate::state::boundary::Boundary;
use crate::state::cell::ShearCell;
use crate::state::grains::Grains;
use granular_core::Vector;

/// The loosest packing a checkpoint may hold, as a solid fraction: the project prepares its
/// packings from 0.3 and shears them near 0.55-0.65; a cell a hundred times the grains' volume
/// has no contacts left to shear (and a neighbour search over it would be mostly empty bins).
pub const MIN_SOLID_FRACTION: f64 = 0.01;

fn invalid(message: String) -> SimError {
    SimError::Invalid(format!("checkpoint: {message}"))
}

fn finite_vectors(what: &str, values: &[Vector]) -> Result<(), SimError> {
    match values
        .iter()
        .position(|v| !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()))
    {
        Some(i) => Err(invalid(format!(
            "{what}[{i}] = {:?} is not finite",
            values[i]
        ))),
        None => Ok(()),
    }
}

fn positive(what: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(format!("{what} = {value} must be finite and > 0")))
    }
}

fn length(what: &str, len: usize, expected: usize, of: &str) -> Result<(), SimError> {
    if len == expected {
        Ok(())
    } else {
        Err(invalid(format!(
            "{what} holds {len} entries but there are {expected} {of}"
        )))
    }
}

impl Simulation {
    /// Check every field against the others and its limit; the error names the field, the
    /// value and the limit.
    pub fn validate(&self) -> Result<(), SimError> {
        self.kernel.validate_law()?;
        let g = &self.grains;
        let n = g.len();
        if n < 2 {
            return Err(invalid(format!("{n} grains: at least 2 are needed")));
        }
        for (what, len) in [
            ("grains.velocity", g.velocity.len()),
            ("grains.angular_velocity", g.angular_velocity.len()),
            ("grains.radius", g.radius.len()),
            ("grains.mass", g.mass.len()),
            ("force", self.force.len()),
            ("torque", self.torque.len()),
            ("contact_counts", self.contact_counts.len()),
            (
                "neighbors.displacement",
                self.neighbors.displacement_count(),
            ),
        ] {
            length(what, len, n, "grains")?;
        }
        if !g.id.is_empty() {
            length("grains.id", g.id.len(), n, "grains")?;
            // Each identifier once: a permutation of the indices.
            let mut seen = vec![false; n];
            for (i, &id) in g.id.iter().enumerate() {
                match seen.get_mut(id as usize) {
                    Some(once) if !*once => *once = true,
                    _ => {
                        return Err(invalid(format!(
                            "grains.id[{i}] = {id}: the identifiers must be 0 to {} (the \
                             grains), each once",
                            n - 1
                        )));
                    }
                }
            }
        }
        let table = self.kernel.table_len();
        if table > 0 {
            let count = table.isqrt();
            if count * count != table
                || g.material.len() != n
                || g.material.iter().any(|&m| usize::from(m) >= count)
            {
                return Err(invalid(format!(
                    "material_laws: {} laws (a square table) for {} grain materials of {n} grains, \
                     each below the table's size",
                    table,
                    g.material.len()
                )));
            }
        }
        length(
            "histories",
            self.kernel.history_count(),
            self.neighbors.pairs.len(),
            "pairs",
        )?;
        finite_vectors("grains.position", &g.position)?;
        finite_vectors("grains.velocity", &g.velocity)?;
        finite_vectors("grains.angular_velocity", &g.angular_velocity)?;
        finite_vectors("force", &self.force)?;
        finite_vectors("torque", &self.torque)?;
        finite_vectors("contacts.elastic_virial", &[self.contacts.elastic_virial])?;
        self.neighbors.check(n).map_err(invalid)?;
        if self.stress_pending && self.neighbors.crossings().len() != n {
            return Err(invalid(format!(
                "stress_pending without the wraps of the {n} grains (neighbors.crossings)"
            )));
        }
        if !self.image_stress.iter().all(|x| x.is_finite()) {
            return Err(invalid("image_stress is not finite".into()));
        }
        let free = self.free();
        for i in 0..n {
            positive(&format!("grains.radius[{i}]"), g.radius[i])?;
            // Wall grains are infinitely massive (they belong to a rigid wall).
            if i < free || g.mass[i] != f64::INFINITY {
                positive(&format!("grains.mass[{i}]"), g.mass[i])?;
            }
        }
        let mut previous = None;
        for (k, &(i, j)) in self.neighbors.pairs.iter().enumerate() {
            if !(i < j && (j as usize) < n) {
                return Err(invalid(format!(
                    "neighbors.pairs[{k}] = ({i}, {j}): a pair needs i < j < {n} (the grains)"
                )));
            }
            if previous.is_some_and(|p| p >= (i, j)) {
                return Err(invalid(format!(
                    "neighbors.pairs[{k}] = ({i}, {j}) is out of order: pairs are sorted and \
                     distinct"
                )));
            }
            previous = Some((i, j));
        }
        for a in 0..3 {
            positive(&format!("cell.length[{a}]"), self.cell.length[a])?;
        }
        let solid = g.solid_volume() / self.cell.volume();
        if solid.is_nan() || solid < MIN_SOLID_FRACTION {
            return Err(invalid(format!(
                "the cell {:?} holds a solid fraction of {solid:.3e}, under the least a packing \
                 may have, {MIN_SOLID_FRACTION}",
                self.cell.length
            )));
        }
        for (what, value) in [
            ("cell.shear_offset", self.cell.shear_offset),
            ("cell.shear_rate", self.cell.shear_rate),
            ("time", self.time),
            ("global_damping", self.global_damping),
        ] {
            if !value.is_finite() {
                return Err(invalid(format!("{what} = {value} is not finite")));
            }
        }
        if self.global_damping < 0.0 {
            return Err(invalid(format!(
                "global_damping = {} must be >= 0",
                self.global_damping
            )));
        }
        positive("dt", self.dt)?;
        positive("neighbors.skin", self.neighbors.skin)?;
        if let Some(control) = &self.pressure_control {
            positive("pressure_control.target", control.target)?;
            positive("pressure_control.rate", control.rate)?;
            super::controls::check_max_strain("pressure_control.max_strain", control.max_strain)?;
        }
        if let Boundary::Walls(walls) = &self.boundary
            && !(walls.free <= walls.top_start && walls.top_start <= n && walls.free >= 1)
        {
            return Err(invalid(format!(
                "walls.free = {} and walls.top_start = {} must satisfy 1 <= free <= top_start \
                 <= {n} (the grains)",
                walls.free, walls.top_start
            )));
        }
        if let Boundary::Walls(walls) = &self.boundary
            && !(walls.speed.is_finite() && walls.speed >= 0.0)
        {
            return Err(invalid(format!(
                "walls.speed = {} must be finite and >= 0",
                walls.speed
            )));
        }
        // Every step leaves the grains in the cell (a strain keeps them there: the cell's
        // lengths and the positions scale alike).
        check_inside(&self.cell, g).map_err(invalid)
    }
}

/// Whether every grain lies in the cell, `[0, L]` along each axis: the pairs' images are found
/// for grains in it ([`crate::state::cell::IMAGE_CODES`]). An error names the first that does
/// not.
pub(super) fn check_inside(cell: &ShearCell, g: &Grains) -> Result<(), String> {
    let l = cell.length;
    if let Some(i) = (0..g.len()).find(|&i| {
        let p = g.position[i];
        !(0..3).all(|a| (0.0..=l[a]).contains(&p[a]))
    }) {
        return Err(format!(
            "grains.position[{i}] = {:?} lies outside the cell [0, {}] x [0, {}] x [0, {}]",
            g.position[i], l.x, l.y, l.z
        ));
    }
    Ok(())
}
