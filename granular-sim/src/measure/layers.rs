//! Measurements in a layer `y0 <= y < y1`: the stress of Eq. 7 and every quantity of Eqs. 5, 6
//! and 8, coarse grained over the layer.
//!
//! Weights: a grain counts by the fraction of its volume inside the layer; a contact by the
//! fraction of its branch (centre to centre) inside the layer, for its stress `l (x) f`
//! (the usual slab coarse graining) and for its count, elastic energy and dissipation alike. The
//! local mean flow is the weighted least-squares line `v_x = a + gammadot y` over the layer's
//! grains; `T_p` and the kinetic stress are taken relative to it.

use crate::SimError;
use crate::simulation::Simulation;
use granular_core::{Tensor, Vector};
use serde::Serialize;

/// One sample of a layer.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LayerSample {
    /// Lower edge.
    pub bottom: f64,
    /// Upper edge.
    pub top: f64,
    /// Volume `Lx Lz (y1 - y0)`.
    pub volume: f64,
    /// Contact stress `sum w l (x) f / V` (compression positive).
    pub contact_stress: Tensor,
    /// Kinetic stress `sum w m v' (x) v' / V`.
    pub kinetic_stress: Tensor,
    /// Grains in the layer (volume-weighted).
    pub grains: f64,
    /// Contacts in the layer (branch-weighted).
    pub contacts: f64,
    /// Solid volume in the layer.
    pub solid_volume: f64,
    /// Local shear rate, the slope of `v_x(y)`.
    pub shear_rate: f64,
    /// Mean `v_x` at the layer's middle.
    pub velocity: f64,
    /// Elastic energy of the layer's contacts.
    pub elastic: f64,
    /// Kinetic energy of the layer's grains relative to the local flow (translation + rotation).
    pub kinetic: f64,
    /// Dissipation rate of the layer's contacts.
    pub dissipation: f64,
    /// Its sliding part (Eq. 8).
    pub sliding: f64,
    /// Work rate of the stiffness change on the springs (netted out of `dissipation`).
    pub stiffness: f64,
}

/// Fraction of a sphere of radius `r` centred at `c` that lies in `[y0, y1)`.
pub fn sphere_fraction(c: f64, r: f64, y0: f64, y1: f64) -> f64 {
    let a = (y0 - c).clamp(-r, r);
    let b = (y1 - c).clamp(-r, r);
    if b <= a {
        return 0.0;
    }
    let cap = |s: f64| r * r * s - s * s * s / 3.0;
    (cap(b) - cap(a)) / (4.0 / 3.0 * r * r * r)
}

/// Fraction of the segment from `ya` to `yb` that lies in `[y0, y1)` (a flat segment counts
/// whole when it lies in the layer).
pub fn segment_fraction(ya: f64, yb: f64, y0: f64, y1: f64) -> f64 {
    let (low, high) = if ya <= yb { (ya, yb) } else { (yb, ya) };
    if high - low <= 0.0 {
        return if (y0..y1).contains(&low) { 1.0 } else { 0.0 };
    }
    ((high.min(y1) - low.max(y0)) / (high - low)).max(0.0)
}

impl LayerSample {
    /// Total stress (contact + kinetic).
    pub fn stress(&self) -> Tensor {
        self.contact_stress + self.kinetic_stress
    }

    /// `sigma_yy`, total.
    pub fn pressure(&self) -> f64 {
        self.stress()[(1, 1)]
    }

    /// The mean stress `tr(sigma) / 3`, total.
    pub fn mean_stress(&self) -> f64 {
        self.stress().trace() / 3.0
    }

    /// Eq. 7 with the total stress over the mean stress, `-sigma_yx / p`.
    pub fn mu_mean_stress(&self) -> f64 {
        -self.stress()[(1, 0)] / self.mean_stress()
    }

    /// Eq. 7 with the contact stress alone, `-sigma_yx / sigma_yy`.
    pub fn mu_contact(&self) -> f64 {
        -self.contact_stress[(1, 0)] / self.contact_stress[(1, 1)]
    }

    /// Eq. 7 with the total stress.
    pub fn mu_total(&self) -> f64 {
        let s = self.stress();
        -s[(1, 0)] / s[(1, 1)]
    }

    /// `Z = 2 N_c / N_p` in the layer.
    pub fn coordination(&self) -> f64 {
        2.0 * self.contacts / self.grains
    }

    /// Solid fraction.
    pub fn solid_fraction(&self) -> f64 {
        self.solid_volume / self.volume
    }

    /// Local inertial number `gammadot d / sqrt(sigma_yy / rho)`.
    pub fn inertial(&self, diameter: f64, density: f64) -> f64 {
        self.shear_rate * diameter / (self.pressure() / density).sqrt()
    }

    /// `Gamma~ = pi d^2 sigma_yy^(3/2) / (3 sqrt(rho))` with the layer's `sigma_yy`.
    pub fn gamma_tilde(&self, diameter: f64, density: f64) -> f64 {
        core::f64::consts::PI * diameter * diameter * self.pressure().powf(1.5)
            / (3.0 * density.sqrt())
    }

    /// `<U_c>`.
    pub fn elastic_per_contact(&self) -> f64 {
        self.elastic / self.contacts
    }

    /// `<T_p>`.
    pub fn kinetic_per_grain(&self) -> f64 {
        self.kinetic / self.grains
    }

    /// `<Gamma_c>`.
    pub fn dissipation_per_contact(&self) -> f64 {
        self.dissipation / self.contacts
    }

    /// Eq. 5, `(Z phi / I) <Gamma_c> / Gamma~` (the steady-state term `mu_ss` of Eq. 6).
    pub fn mu_eq5(&self, diameter: f64, density: f64) -> f64 {
        self.coordination() * self.solid_fraction() / self.inertial(diameter, density)
            * self.dissipation_per_contact()
            / self.gamma_tilde(diameter, density)
    }

    /// The stored-energy density of Eq. 6, `Z phi <U_c> + 2 phi <T_p>`.
    pub fn stored_energy_term(&self) -> f64 {
        self.solid_fraction()
            * (self.coordination() * self.elastic_per_contact() + 2.0 * self.kinetic_per_grain())
    }
}

/// The flowing grains and contacts of `sim` in `[y0, y1)`.
pub fn sample(sim: &Simulation, y0: f64, y1: f64) -> Result<LayerSample, SimError> {
    let g = &sim.grains();
    let free = sim.free();
    // With Lees-Edwards images a grain or a branch near y = 0 or Ly also lies in the image
    // layers above and below, whose grains move faster or slower by gammadot Ly.
    let images: &[(f64, f64)] = match &sim.walls() {
        Some(_) => &[(0.0, 0.0)],
        None => &[
            (0.0, 0.0),
            (sim.cell().length.y, sim.cell().image_velocity()),
            (-sim.cell().length.y, -sim.cell().image_velocity()),
        ],
    };
    // (grain, weight, y, v) of every grain image with a part in the layer.
    let entries: Vec<(usize, f64, f64, Vector)> = (0..free)
        .flat_map(|i| {
            images.iter().filter_map(move |&(shift, speed)| {
                let y = g.position[i].y + shift;
                let w = sphere_fraction(y, g.radius[i], y0, y1);
                (w > 0.0).then(|| (i, w, y, g.velocity[i] + Vector::new(speed, 0.0, 0.0)))
            })
        })
        .collect();
    // Weighted least-squares line v_x = a + gammadot (y - y_mid).
    let middle = 0.5 * (y0 + y1);
    let (mut sw, mut sy, mut sv) = (0.0, 0.0, 0.0);
    for &(_, w, y, v) in &entries {
        sw += w;
        sy += w * (y - middle);
        sv += w * v.x;
    }
    let (my, mv) = (sy / sw, sv / sw);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for &(_, w, y, v) in &entries {
        let dy = y - middle - my;
        sxy += w * dy * (v.x - mv);
        sxx += w * dy * dy;
    }
    let shear_rate = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let velocity = mv - shear_rate * my;
    let volume = sim.cell().length.x * sim.cell().length.z * (y1 - y0);
    let mut out = LayerSample {
        bottom: y0,
        top: y1,
        volume,
        shear_rate,
        velocity,
        ..LayerSample::default()
    };
    for &(i, w, y, v) in &entries {
        let v = v - Vector::new(velocity + shear_rate * (y - middle), 0.0, 0.0);
        out.grains += w;
        out.solid_volume += w * 4.0 / 3.0 * core::f64::consts::PI * g.radius[i].powi(3);
        out.kinetic_stress += v * v.transpose() * (w * g.mass[i]);
        out.kinetic += w
            * (0.5 * g.mass[i] * v.norm_squared()
                + 0.5 * g.inertia(i) * g.angular_velocity[i].norm_squared());
    }
    for c in sim.contact_records()? {
        let yi = g.position[c.i].y;
        let w: f64 = images
            .iter()
            .map(|(shift, _)| segment_fraction(yi + shift - c.branch.y, yi + shift, y0, y1))
            .sum();
        if w == 0.0 {
            continue;
        }
        out.contacts += w;
        out.contact_stress += granular_core::stress_contribution(&c.branch, &c.force) * w;
        out.elastic += w * c.elastic;
        out.dissipation += w * c.dissipation;
        out.sliding += w * c.sliding;
        out.stiffness += w * c.stiffness;
    }
    out.contact_stress /= volume;
    out.kinetic_stress /= volume;
    Ok(out)
}

/// `layers` equal layers across the flowing region (between the walls, or the whole cell).
pub fn profile(sim: &Simulation, layers: usize) -> Result<Vec<LayerSample>, SimError> {
    let (low, high) = match &sim.walls() {
        Some(w) => (w.bottom_surface, w.top_surface),
        None => (0.0, sim.cell().length.y),
    };
    let width = (high - low) / layers as f64;
    (0..layers)
        .map(|k| {
            let y0 = low + width * k as f64;
            sample(sim, y0, y0 + width)
        })
        .collect()
}

/// The middle layer, `fraction` of the flowing region thick.
pub fn middle(sim: &Simulation, fraction: f64) -> Result<LayerSample, SimError> {
    let (low, high) = match &sim.walls() {
        Some(w) => (w.bottom_surface, w.top_surface),
        None => (0.0, sim.cell().length.y),
    };
    let centre = 0.5 * (low + high);
    let half = 0.5 * fraction * (high - low);
    sample(sim, centre - half, centre + half)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_add_up() {
        // Three layers covering a sphere hold all of it; a segment split likewise.
        let (c, r) = (0.3, 0.5);
        let total = sphere_fraction(c, r, -1.0, 0.1)
            + sphere_fraction(c, r, 0.1, 0.45)
            + sphere_fraction(c, r, 0.45, 2.0);
        assert!((total - 1.0).abs() < 1e-14, "{total}");
        assert!((sphere_fraction(c, r, c, 5.0) - 0.5).abs() < 1e-14);
        let s = segment_fraction(0.0, 1.0, -1.0, 0.25) + segment_fraction(1.0, 0.0, 0.25, 3.0);
        assert!((s - 1.0).abs() < 1e-14);
        assert_eq!(segment_fraction(0.2, 0.2, 0.0, 1.0), 1.0);
        assert_eq!(segment_fraction(0.2, 0.2, 0.5, 1.0), 0.0);
    }
}
