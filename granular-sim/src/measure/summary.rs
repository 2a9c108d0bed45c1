//! Block averages (docs/physics.md §2): each block's means, the summary of a steady run as each
//! quantity's mean over blocks with its standard error, and the layer profiles.

use serde::Serialize;

/// A mean and its standard error over blocks. NaN where not measured (Eq. 5 without the
/// ledger), which JSON writes as `null` and which loads back as NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Mean over blocks.
    #[serde(deserialize_with = "nan_if_null")]
    pub mean: f64,
    /// Standard error of the mean (block standard deviation / sqrt(blocks)).
    #[serde(deserialize_with = "nan_if_null")]
    pub error: f64,
}

/// A number, or NaN where JSON holds `null` (serde_json's writing of NaN).
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    <Option<f64> as serde::Deserialize>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}

/// What a summary written before a quantity was measured holds for it.
fn unmeasured() -> Estimate {
    Estimate {
        mean: f64::NAN,
        error: f64::NAN,
    }
}

/// Mean and standard error of block values.
pub fn estimate(values: &[f64]) -> Estimate {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = if values.len() > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    Estimate {
        mean,
        error: (variance / n).sqrt(),
    }
}

/// Block-averaged steady-state measurements.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ShearSummary {
    /// Inertial number `gammadot d / sqrt(P / rho)` with the measured P.
    pub inertial_number: Estimate,
    /// `sigma_yy` (contact + kinetic).
    pub pressure: Estimate,
    /// The mean stress `p = tr(sigma) / 3` (contact + kinetic), what LAMMPS's `compute
    /// pressure` gives: the other convention for the confining stress.
    #[serde(default = "unmeasured")]
    pub mean_stress: Estimate,
    /// Inertial number with the mean stress, `gammadot d / sqrt(p / rho)`.
    #[serde(default = "unmeasured")]
    pub inertial_number_mean_stress: Estimate,
    /// Imposed shear rate.
    pub shear_rate: f64,
    /// Solid fraction.
    pub solid_fraction: Estimate,
    /// Coordination `2 N_c / N`.
    pub coordination: Estimate,
    /// Coordination without rattlers (grains with fewer than 2 contacts, removed repeatedly).
    pub coordination_nonrattler: Estimate,
    /// Rate of dilatation `(d ln Ly / dt) / gammadot` (0 in steady state).
    pub beta: Estimate,
    /// Least-squares slope of `v_x` against `y` over all grains, averaged over the samples: the
    /// shear rate the grains actually have.
    pub velocity_profile_slope: Estimate,
    /// `-sigma_yx / sigma_yy`, contact stress only.
    pub mu_eq7_contact: Estimate,
    /// `-sigma_yx / sigma_yy`, total stress.
    pub mu_eq7_total: Estimate,
    /// `-sigma_yx / p` with the mean stress `p = tr(sigma) / 3`, total stress.
    #[serde(default = "unmeasured")]
    pub mu_eq7_mean_stress: Estimate,
    /// Eq. 5, `(Z phi / I) <Gamma_c> / Gamma~`, with `Gamma_c` the net energy a contact takes
    /// from the flow: its dissipation less the work its stiffness change does on the tangential
    /// spring (the ledger's `stiffness_change`, an energy source of the Hertz-scaled spring).
    pub mu_eq5: Estimate,
    /// `mu_eq5 - mu_eq7_total` block by block: its error is that of the difference, smaller than
    /// the two errors combined because both follow the same fluctuations.
    pub mu_eq5_minus_eq7: Estimate,
    /// The pressure control's work in Eq. 5's form, `-W_p / (gammadot sigma_yy V t)`: what the
    /// control takes out of the flow, so that Eq. 7 = Eq. 5 + this, up to the ledger residual.
    pub mu_pressure_control: Estimate,
    /// `mu_eq5 + mu_pressure_control - mu_eq7_total` block by block: what the energy balance
    /// leaves unexplained (the integrator's residual, in Eq. 5's form).
    pub mu_unexplained: Estimate,
    /// `mu_eq7_total - mu_eq7_contact` block by block: what the kinetic stress adds.
    pub mu_kinetic: Estimate,
    /// The stiffness-change work in Eq. 5's form (`mu_eq5 + mu_stiffness` is Eq. 5 with the
    /// dissipation alone).
    pub mu_stiffness: Estimate,
    /// Eq. 8, viscous part: the net contact loss but that of sliding contacts.
    pub mu_n: Estimate,
    /// Eq. 8, sliding part: the tangential work of contacts at the Coulomb limit.
    pub mu_s: Estimate,
    /// `Gamma~ = pi d^2 sigma_yy^(3/2) / (3 sqrt(rho))`.
    pub gamma_tilde: Estimate,
    /// Viscous dissipation rate per contact (total less sliding).
    pub gamma_n_per_contact: Estimate,
    /// Sliding dissipation rate per contact (tangential work at the Coulomb limit).
    pub gamma_s_per_contact: Estimate,
    /// Kinetic energy per grain relative to the mean flow, `<T_p>`.
    pub kinetic_per_grain: Estimate,
    /// Elastic energy per contact, `<U_c>`.
    pub elastic_per_contact: Estimate,
    /// Flowing grains (the walls' not counted).
    #[serde(default)]
    pub particles: usize,
    /// Strain measured over.
    pub strain: f64,
    /// Strain sheared before measuring: the fixed transient plus what the steady-state test
    /// needed.
    pub transient_strain: f64,
    /// Steps of the whole run.
    pub steps: u64,
    /// Whole-run throughput.
    pub particle_steps_per_second: f64,
    /// Ledger residual over the measurement, as a fraction of the dissipation (NaN without
    /// the ledger).
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_residual_fraction: f64,
}

/// Layers of the measured profiles.
pub const PROFILE_LAYERS: usize = 10;

/// One layer of a profile along y: sums over samples until [`ProfileRow::mean`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct ProfileRow {
    /// Height of the layer's middle.
    pub y: f64,
    /// Mean `v_x`.
    pub velocity: f64,
    /// Local shear rate.
    pub shear_rate: f64,
    /// Solid fraction.
    pub solid_fraction: f64,
    /// Coordination.
    pub coordination: f64,
    /// `sigma_yy` (total).
    pub pressure: f64,
    /// `-sigma_yx` (total).
    pub shear_stress: f64,
    /// Samples summed.
    pub samples: f64,
}

impl ProfileRow {
    /// Add one sample of the layer.
    pub fn add(&mut self, layer: &crate::measure::layers::LayerSample) {
        let stress = layer.stress();
        self.y += 0.5 * (layer.bottom + layer.top);
        self.velocity += layer.velocity;
        self.shear_rate += layer.shear_rate;
        self.solid_fraction += layer.solid_fraction();
        self.coordination += layer.coordination();
        self.pressure += stress[(1, 1)];
        self.shear_stress += -stress[(1, 0)];
        self.samples += 1.0;
    }

    /// The means of the samples added.
    pub fn mean(&self) -> Self {
        let n = self.samples.max(1.0);
        Self {
            y: self.y / n,
            velocity: self.velocity / n,
            shear_rate: self.shear_rate / n,
            solid_fraction: self.solid_fraction / n,
            coordination: self.coordination / n,
            pressure: self.pressure / n,
            shear_stress: self.shear_stress / n,
            samples: self.samples,
        }
    }
}

/// One block's measurements, each the block's mean (docs/physics.md §2). A checkpoint stores
/// a block as an array of the fields in declaration order (checkpoints written before the mean
/// stress was measured hold the first 22: their blocks report no mean-stress values). A value
/// not measured is NaN, which JSON writes as `null` and which loads back as NaN (Eq. 5's
/// fields without the ledger, the balance's residual between walls).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(try_from = "Vec<Option<f64>>", into = "Vec<f64>")]
pub struct BlockRow {
    /// Inertial number with the block's pressure (Eq. 1).
    pub inertial_number: f64,
    /// `sigma_yy`, contact and kinetic.
    pub pressure: f64,
    /// Solid fraction.
    pub solid_fraction: f64,
    /// Coordination `2 N_c / N`.
    pub coordination: f64,
    /// Eq. 7 from the contact stress.
    pub mu_eq7_contact: f64,
    /// Eq. 7 from the total stress.
    pub mu_eq7_total: f64,
    /// Eq. 5 with the net contact loss.
    pub mu_eq5: f64,
    /// Eq. 8, viscous part.
    pub mu_n: f64,
    /// Eq. 8, sliding part.
    pub mu_s: f64,
    /// `Gamma~`.
    pub gamma_tilde: f64,
    /// Viscous loss rate per contact.
    pub gamma_n_per_contact: f64,
    /// Sliding loss rate per contact.
    pub gamma_s_per_contact: f64,
    /// `<T_p>`.
    pub kinetic_per_grain: f64,
    /// `<U_c>`.
    pub elastic_per_contact: f64,
    /// Coordination without rattlers.
    pub coordination_nonrattler: f64,
    /// Rate of dilatation over the block.
    pub beta: f64,
    /// Slope of `v_x` against `y`.
    pub velocity_profile_slope: f64,
    /// The stiffness-change work in Eq. 5's form.
    pub mu_stiffness: f64,
    /// Eq. 5 less Eq. 7 (total).
    pub mu_eq5_minus_eq7: f64,
    /// Eq. 7 total less contact.
    pub mu_kinetic: f64,
    /// The pressure control's work in Eq. 5's form.
    pub mu_pressure_control: f64,
    /// Eq. 5 + pressure control - Eq. 7: what the balance leaves unexplained.
    pub mu_unexplained: f64,
    /// The mean stress `p = tr(sigma) / 3`, contact and kinetic (LAMMPS's `compute pressure`).
    pub mean_stress: f64,
    /// Inertial number with the mean stress, `gammadot d / sqrt(p / rho)`.
    pub inertial_number_mean_stress: f64,
    /// Eq. 7 from the total stress over the mean stress, `-sigma_yx / p`.
    pub mu_eq7_mean_stress: f64,
}

/// Fields of [`BlockRow`], and those it had before the mean stress was measured.
const FIELDS: usize = 25;
const FIELDS_BEFORE_MEAN_STRESS: usize = 22;

impl TryFrom<Vec<Option<f64>>> for BlockRow {
    type Error = String;
    fn try_from(values: Vec<Option<f64>>) -> Result<Self, String> {
        let mut values: Vec<f64> = values.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        match values.len() {
            FIELDS_BEFORE_MEAN_STRESS => values.resize(FIELDS, f64::NAN),
            FIELDS => {}
            n => {
                return Err(format!(
                    "a block row holds {n} values, not {FIELDS_BEFORE_MEAN_STRESS} or {FIELDS}"
                ));
            }
        }
        let mut fields = [0.0; FIELDS];
        fields.copy_from_slice(&values);
        Ok(fields.into())
    }
}

impl From<BlockRow> for Vec<f64> {
    fn from(b: BlockRow) -> Self {
        <[f64; FIELDS]>::from(b).to_vec()
    }
}

impl From<[f64; FIELDS]> for BlockRow {
    fn from(
        [
            inertial_number,
            pressure,
            solid_fraction,
            coordination,
            mu_eq7_contact,
            mu_eq7_total,
            mu_eq5,
            mu_n,
            mu_s,
            gamma_tilde,
            gamma_n_per_contact,
            gamma_s_per_contact,
            kinetic_per_grain,
            elastic_per_contact,
            coordination_nonrattler,
            beta,
            velocity_profile_slope,
            mu_stiffness,
            mu_eq5_minus_eq7,
            mu_kinetic,
            mu_pressure_control,
            mu_unexplained,
            mean_stress,
            inertial_number_mean_stress,
            mu_eq7_mean_stress,
        ]: [f64; FIELDS],
    ) -> Self {
        Self {
            inertial_number,
            pressure,
            solid_fraction,
            coordination,
            mu_eq7_contact,
            mu_eq7_total,
            mu_eq5,
            mu_n,
            mu_s,
            gamma_tilde,
            gamma_n_per_contact,
            gamma_s_per_contact,
            kinetic_per_grain,
            elastic_per_contact,
            coordination_nonrattler,
            beta,
            velocity_profile_slope,
            mu_stiffness,
            mu_eq5_minus_eq7,
            mu_kinetic,
            mu_pressure_control,
            mu_unexplained,
            mean_stress,
            inertial_number_mean_stress,
            mu_eq7_mean_stress,
        }
    }
}

impl From<BlockRow> for [f64; FIELDS] {
    fn from(b: BlockRow) -> Self {
        [
            b.inertial_number,
            b.pressure,
            b.solid_fraction,
            b.coordination,
            b.mu_eq7_contact,
            b.mu_eq7_total,
            b.mu_eq5,
            b.mu_n,
            b.mu_s,
            b.gamma_tilde,
            b.gamma_n_per_contact,
            b.gamma_s_per_contact,
            b.kinetic_per_grain,
            b.elastic_per_contact,
            b.coordination_nonrattler,
            b.beta,
            b.velocity_profile_slope,
            b.mu_stiffness,
            b.mu_eq5_minus_eq7,
            b.mu_kinetic,
            b.mu_pressure_control,
            b.mu_unexplained,
            b.mean_stress,
            b.inertial_number_mean_stress,
            b.mu_eq7_mean_stress,
        ]
    }
}

/// What one block of a steady shear run measured over the whole cell: means over its samples,
/// loss rates over its duration. [`BlockRow::new`] makes the Eq. 5, 7 and 8 values of it, the
/// one place they are written, for granular's own runs and for a run on LAMMPS alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockMeans {
    /// The imposed shear rate.
    pub shear_rate: f64,
    /// Equivalent diameter `d` of Eq. 1.
    pub diameter: f64,
    /// Grain density.
    pub density: f64,
    /// Flowing grains `N` (the contacts are `Z N / 2`).
    pub grains: usize,
    /// `sigma_yy`, contact and kinetic.
    pub pressure: f64,
    /// `tr(sigma) / 3`, contact and kinetic.
    pub mean_stress: f64,
    /// `-sigma_yx`, contact and kinetic.
    pub shear_stress: f64,
    /// `-sigma_yx` of the contacts.
    pub contact_shear_stress: f64,
    /// `sigma_yy` of the contacts.
    pub contact_pressure: f64,
    /// Coordination `Z = 2 N_c / N`.
    pub coordination: f64,
    /// Solid fraction `phi`.
    pub solid_fraction: f64,
    /// Kinetic energy per grain relative to the flow.
    pub kinetic_per_grain: f64,
    /// Elastic energy per contact (NaN without the ledger).
    pub elastic_per_contact: f64,
    /// Coordination without rattlers (NaN where not measured).
    pub coordination_nonrattler: f64,
    /// Slope of `v_x` against `y` (NaN where not measured).
    pub velocity_profile_slope: f64,
    /// Net contact loss rate: the dissipation less the stiffness-change work (NaN without the
    /// ledger).
    pub dissipation: f64,
    /// Eq. 8's sliding loss rate ([`granular_core::sliding_power`] summed).
    pub sliding: f64,
    /// The stiffness-change work rate (an energy source).
    pub stiffness: f64,
    /// The pressure control's work in Eq. 5's form, `-W_p / (gammadot sigma_yy V t)` (0 at
    /// constant volume).
    pub pressure_control: f64,
    /// Rate of dilatation `(d ln Ly / dt) / gammadot` over the block.
    pub beta: f64,
}

impl BlockRow {
    /// The block's row: Eq. 1's `I` and `Gamma~` from the block's pressure, Eq. 5 (and Eq. 8's
    /// parts) from the loss rates per contact, Eq. 7 from the stresses.
    pub fn new(m: &BlockMeans) -> Self {
        let (p, z, phi) = (m.pressure, m.coordination, m.solid_fraction);
        let (d, rho, shear_rate) = (m.diameter, m.density, m.shear_rate);
        let contacts = z * m.grains as f64 / 2.0;
        let inertial = shear_rate * d / (p / rho).sqrt();
        let gamma_tilde = core::f64::consts::PI * d * d * p.powf(1.5) / (3.0 * rho.sqrt());
        let eq5 = |rate: f64| z * phi / inertial * (rate / contacts) / gamma_tilde;
        let viscous = m.dissipation - m.sliding;
        let mu_total = m.shear_stress / p;
        let mu_contact = m.contact_shear_stress / m.contact_pressure;
        BlockRow {
            inertial_number: inertial,
            pressure: p,
            solid_fraction: phi,
            coordination: z,
            mu_eq7_contact: mu_contact,
            mu_eq7_total: mu_total,
            mu_eq5: eq5(m.dissipation),
            mu_n: eq5(viscous),
            mu_s: eq5(m.sliding),
            gamma_tilde,
            gamma_n_per_contact: viscous / contacts,
            gamma_s_per_contact: m.sliding / contacts,
            kinetic_per_grain: m.kinetic_per_grain,
            elastic_per_contact: m.elastic_per_contact,
            coordination_nonrattler: m.coordination_nonrattler,
            beta: m.beta,
            velocity_profile_slope: m.velocity_profile_slope,
            mu_stiffness: eq5(m.stiffness),
            mu_eq5_minus_eq7: eq5(m.dissipation) - mu_total,
            mu_kinetic: mu_total - mu_contact,
            mu_pressure_control: m.pressure_control,
            mu_unexplained: eq5(m.dissipation) + m.pressure_control - mu_total,
            mean_stress: m.mean_stress,
            inertial_number_mean_stress: shear_rate * d / (m.mean_stress / rho).sqrt(),
            mu_eq7_mean_stress: m.shear_stress / m.mean_stress,
        }
    }
}

/// The summary of block rows: each column's mean and standard error.
#[allow(clippy::too_many_arguments)]
pub fn summary_from_blocks(
    blocks: &[BlockRow],
    particles: usize,
    shear_rate: f64,
    strain: f64,
    transient_strain: f64,
    steps: u64,
    particle_steps_per_second: f64,
    energy_residual_fraction: f64,
) -> ShearSummary {
    let column = |k: fn(&BlockRow) -> f64| estimate(&blocks.iter().map(k).collect::<Vec<_>>());
    ShearSummary {
        inertial_number: column(|b| b.inertial_number),
        pressure: column(|b| b.pressure),
        mean_stress: column(|b| b.mean_stress),
        inertial_number_mean_stress: column(|b| b.inertial_number_mean_stress),
        shear_rate,
        solid_fraction: column(|b| b.solid_fraction),
        coordination: column(|b| b.coordination),
        coordination_nonrattler: column(|b| b.coordination_nonrattler),
        beta: column(|b| b.beta),
        velocity_profile_slope: column(|b| b.velocity_profile_slope),
        mu_eq7_contact: column(|b| b.mu_eq7_contact),
        mu_eq7_total: column(|b| b.mu_eq7_total),
        mu_eq7_mean_stress: column(|b| b.mu_eq7_mean_stress),
        mu_eq5: column(|b| b.mu_eq5),
        mu_stiffness: column(|b| b.mu_stiffness),
        mu_eq5_minus_eq7: column(|b| b.mu_eq5_minus_eq7),
        mu_kinetic: column(|b| b.mu_kinetic),
        mu_pressure_control: column(|b| b.mu_pressure_control),
        mu_unexplained: column(|b| b.mu_unexplained),
        mu_n: column(|b| b.mu_n),
        mu_s: column(|b| b.mu_s),
        gamma_tilde: column(|b| b.gamma_tilde),
        gamma_n_per_contact: column(|b| b.gamma_n_per_contact),
        gamma_s_per_contact: column(|b| b.gamma_s_per_contact),
        kinetic_per_grain: column(|b| b.kinetic_per_grain),
        elastic_per_contact: column(|b| b.elastic_per_contact),
        particles,
        strain,
        transient_strain,
        steps,
        particle_steps_per_second,
        energy_residual_fraction,
    }
}

/// The dimensional fields of a summary and their dimensions, in the scene's own consistent
/// units of mass `M`, length `L` and time `T` (the units its `[material]`, `[grains]` and
/// `[cell]` are written in); every other field is dimensionless (I, mu, phi, Z, the strains,
/// beta and the fractions) or a count, but `particle_steps_per_second` (per second of wall
/// time).
pub const UNITS: [(&str, &str); 10] = [
    ("pressure", "M L^-1 T^-2 (stress, as cell.pressure)"),
    ("mean_stress", "M L^-1 T^-2 (stress, as cell.pressure)"),
    ("shear_rate", "T^-1"),
    ("velocity_profile_slope", "T^-1"),
    ("elastic_per_contact", "M L^2 T^-2 (energy)"),
    ("kinetic_per_grain", "M L^2 T^-2 (energy)"),
    ("gamma_n_per_contact", "M L^2 T^-3 (power)"),
    ("gamma_s_per_contact", "M L^2 T^-3 (power)"),
    ("gamma_tilde", "M L^2 T^-3 (power)"),
    ("particle_steps_per_second", "1/s of wall time"),
];

/// [`UNITS`] as a JSON object, field to dimension.
pub fn units_json() -> serde_json::Value {
    serde_json::Value::Object(
        UNITS
            .iter()
            .map(|(k, v)| (k.to_string(), serde_json::Value::from(*v)))
            .collect(),
    )
}

/// The summary as one flat JSON object: each mean under its name with an `_err` twin.
pub fn flat_json(summary: &ShearSummary) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(summary) {
        for (key, value) in fields {
            match (value.get("mean"), value.get("error")) {
                (Some(mean), Some(error)) => {
                    out.insert(format!("{key}_err"), error.clone());
                    out.insert(key, mean.clone());
                }
                _ => {
                    out.insert(key, value);
                }
            }
        }
    }
    serde_json::Value::Object(out)
}

#[cfg(test)]
mod tests {
    use super::BlockRow;

    /// A block row round-trips through its array; one of the 22 values written before the mean
    /// stress was measured loads with those fields NaN; any other length is refused, named.
    #[test]
    fn block_rows_load_from_both_lengths() {
        let row = BlockRow {
            mean_stress: 0.95,
            mu_eq7_total: 0.4,
            ..BlockRow::default()
        };
        let text = serde_json::to_string(&row).unwrap();
        assert_eq!(serde_json::from_str::<BlockRow>(&text).unwrap(), row);
        let old: BlockRow = serde_json::from_str(&format!("[{}]", ["0.5"; 22].join(","))).unwrap();
        assert_eq!(old.mu_unexplained, 0.5);
        assert!(old.mean_stress.is_nan() && old.mu_eq7_mean_stress.is_nan());
        let error = serde_json::from_str::<BlockRow>("[1, 2]").unwrap_err();
        assert!(error.to_string().contains("holds 2 values"), "{error}");
    }

    /// A value not measured (NaN, written `null`) loads back as NaN: a block between walls,
    /// whose balance residual is not measured, or one without the ledger.
    #[test]
    fn a_block_row_with_values_not_measured_round_trips() {
        let row = BlockRow {
            mu_eq7_total: 0.4,
            mu_unexplained: f64::NAN,
            mu_eq5: f64::NAN,
            ..BlockRow::default()
        };
        let text = serde_json::to_string(&row).unwrap();
        assert!(text.contains("null"), "{text}");
        let back: BlockRow = serde_json::from_str(&text).unwrap();
        assert!(back.mu_unexplained.is_nan() && back.mu_eq5.is_nan());
        assert_eq!(back.mu_eq7_total, 0.4);
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
    }
}
