//! A scene's material (the `[material]` table): the contact law (its models by name, its
//! parameters in LAMMPS's numbers or as Young's modulus, Poisson's ratio and a target
//! restitution) and the grain density; and the cell's confining pressure (the `[cell]` table).

use crate::SimError;
use crate::law_choice::{
    AttractionChoice, DampingChoice, FrameChoice, LawSpec, NormalChoice, TangentialChoice,
};
use granular_core::{LammpsParameters, MaterialParameters, RestitutionTarget};
use serde::{Deserialize, Serialize};

/// The law the presets run: LAMMPS `gran/hertz/history` with the normal force clamped at zero
/// (`limit_damping`).
pub const SHEAR_LAW: &str = "hertz + viscoelastic + history, clamped";

fn hertz() -> NormalChoice {
    NormalChoice::Hertz
}
fn viscoelastic() -> DampingChoice {
    DampingChoice::Viscoelastic
}
fn history() -> TangentialChoice {
    TangentialChoice::History
}
fn clamp() -> AttractionChoice {
    AttractionChoice::Clamp
}
fn project() -> FrameChoice {
    FrameChoice::Project
}

/// The `[material]` table. Unknown keys are refused. The stiffness is given either as `kn`
/// (LAMMPS's number) or as `youngs_modulus` and `poisson_ratio` (Hertz only); the normal
/// damping either as its parameter (`gamma_n` for `viscoelastic` and `linear`, `alpha` for
/// `tsuji`) or as a target `restitution` of two small grains meeting head-on at
/// `restitution_speed`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// The material's name, by which `grains.materials` assigns it to size classes (with
    /// several `[[material]]` tables; optional with one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Normal model: `hertz` (default) or `hooke`.
    #[serde(default = "hertz")]
    pub normal: NormalChoice,
    /// Normal damping: `viscoelastic` (default; LAMMPS `gran/*/history`), `tsuji` (a constant
    /// restitution with Hertz), `linear` (a dashpot of constant coefficient) or `none`.
    #[serde(default = "viscoelastic")]
    pub damping: DampingChoice,
    /// Tangential model: `history` (default; LAMMPS's history spring), `mindlin` (its
    /// stiffness growing with the contact radius) or `none` (frictionless: no tangential
    /// history is kept).
    #[serde(default = "history")]
    pub tangential: TangentialChoice,
    /// Whether the damped normal force may pull: `clamp` (default; LAMMPS `limit_damping`) or
    /// `allow`.
    #[serde(default = "clamp")]
    pub attraction: AttractionChoice,
    /// How the tangential history is carried into a new tangent plane: `project` (default;
    /// LAMMPS) or `rotate` (its length kept).
    #[serde(default = "project")]
    pub frame: FrameChoice,
    /// LAMMPS `Kn` (force per area for Hertz, per length for Hooke). Positive; or give
    /// `youngs_modulus`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kn: Option<f64>,
    /// Young's modulus `E` of the grains (Hertz): `Kn = 4 G / (3 (1 - nu))` and, unless `kt` is
    /// given, Mindlin's `Kt = 4 G / (2 - nu)`, `G = E / (2 (1 + nu))` (LAMMPS's `pair gran`
    /// documentation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    /// Poisson's ratio `nu`, in [0, 0.5); with `youngs_modulus` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// LAMMPS `Kt`; left out, LAMMPS's `NULL`, `2/7 Kn` (Mindlin's from `E` and `nu` where those
    /// are given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kt: Option<f64>,
    /// LAMMPS `gamma_n` of `viscoelastic` (1 / (time length) with Hertz: the dashpot is
    /// `m_eff gamma_n v_n sqrt(delta R)`) or `linear` (1 / time). >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_n: Option<f64>,
    /// Tsuji's dimensionless `alpha` (`tsuji` only). >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Target restitution in (0, 1] of two small grains meeting head-on: sets `gamma_n` or
    /// `alpha` (bisection on the impact itself) instead of giving it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// The impact speed of `restitution`; left out, `sqrt(P / rho)` (the flow's velocity scale
    /// at I = 1 for small grains; `tsuji` with Hertz gives one e at every speed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution_speed: Option<f64>,
    /// LAMMPS `gamma_t`; left out, LAMMPS's `NULL`, half the normal `gamma_n` (given or
    /// calibrated), and 0 with `tsuji` or `none` (whose parameter is not a `gamma_n`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_t: Option<f64>,
    /// The grain friction `mu_p` (LAMMPS `xmu`). >= 0; required with `history` or `mindlin`,
    /// refused with `none`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_p: Option<f64>,
    /// Grain density. Required, positive.
    pub density: f64,
}

/// An error naming a `[material]` key, its value and the limit.
fn refuse(key: &str, value: impl std::fmt::Display, limit: &str) -> SimError {
    SimError::Invalid(format!("material.{key} = {value}: {limit}"))
}

/// Check `value` of `key`: finite, and positive (normal, not subnormal: a subnormal stiffness
/// or density gives infinite times and forces) or, where `zero_allowed`, >= 0.
fn checked(key: &str, value: f64, zero_allowed: bool) -> Result<f64, SimError> {
    let fine = value.is_finite()
        && if zero_allowed {
            value >= 0.0
        } else {
            value >= f64::MIN_POSITIVE
        };
    if fine {
        Ok(value)
    } else if zero_allowed {
        Err(refuse(key, value, "must be finite and >= 0"))
    } else {
        Err(refuse(
            key,
            value,
            "must be finite and positive (normal, not subnormal)",
        ))
    }
}

impl Material {
    /// DS1's law with the given numbers (the presets' tables): Hertz, viscoelastic, history.
    pub fn lammps(kn: f64, gamma_n: f64, mu_p: f64, density: f64) -> Self {
        Self {
            name: None,
            normal: NormalChoice::Hertz,
            damping: DampingChoice::Viscoelastic,
            tangential: TangentialChoice::History,
            attraction: AttractionChoice::Clamp,
            frame: FrameChoice::Project,
            kn: Some(kn),
            youngs_modulus: None,
            poisson_ratio: None,
            kt: None,
            gamma_n: Some(gamma_n),
            alpha: None,
            restitution: None,
            restitution_speed: None,
            gamma_t: None,
            mu_p: Some(mu_p),
            density,
        }
    }

    /// The grain density, checked.
    pub fn density(&self) -> Result<f64, SimError> {
        checked("density", self.density, false)
    }

    /// The law this table describes, its damping calibrated where a restitution is given (on two
    /// grains of `small_diameter` at the pressure `pressure`'s velocity scale unless
    /// `restitution_speed` is given); errors name the key (`material.KEY`), the value and the
    /// limit.
    pub fn law(&self, small_diameter: f64, pressure: f64) -> Result<LawSpec, SimError> {
        let density = self.density()?;
        let (kn, material_kt) = self.stiffness()?;
        let kt = match self.kt {
            Some(kt) => checked("kt", kt, false)?,
            None => material_kt.unwrap_or(LammpsParameters::default_kt(kn)),
        };
        let friction = match (self.tangential, self.mu_p) {
            (TangentialChoice::None, None) => 0.0,
            (TangentialChoice::None, Some(mu)) => {
                return Err(refuse(
                    "mu_p",
                    mu,
                    "a frictionless material (tangential = \"none\") takes no mu_p",
                ));
            }
            (_, Some(mu)) => checked("mu_p", mu, true)?,
            (t, None) => {
                return Err(SimError::Invalid(format!(
                    "material.mu_p is required with tangential = \"{t}\" (the grain friction; \
                     tangential = \"none\" for frictionless grains)"
                )));
            }
        };
        let damping_parameter = self.damping_parameter()?;
        let restitution = match self.restitution {
            None => None,
            Some(e) => {
                if !(e.is_finite() && e > 0.0 && e <= 1.0) {
                    return Err(refuse("restitution", e, "must be in (0, 1]"));
                }
                let speed = match self.restitution_speed {
                    Some(v) => checked("restitution_speed", v, false)?,
                    None => (pressure / density).sqrt(),
                };
                let r = 0.5 * small_diameter;
                let m = density * std::f64::consts::PI * small_diameter.powi(3) / 6.0;
                Some(RestitutionTarget {
                    restitution: e,
                    impact_speed: speed,
                    effective_mass: 0.5 * m,
                    effective_radius: 0.5 * r,
                })
            }
        };
        if self.restitution.is_none() && self.restitution_speed.is_some() {
            return Err(SimError::Invalid(
                "material.restitution_speed is the speed of a target restitution: give \
                 material.restitution too"
                    .into(),
            ));
        }
        let mut spec = LawSpec {
            normal: self.normal,
            damping: self.damping,
            tangential: self.tangential,
            kn,
            kt,
            damping_parameter,
            gamma_t: 0.0,
            friction,
            attraction: self.attraction,
            frame: self.frame,
            restitution,
        };
        if restitution.is_some() {
            spec.damping_parameter = spec.law()?.damping_parameter();
            spec.restitution = None;
        }
        spec.gamma_t = match self.gamma_t {
            Some(g) => checked("gamma_t", g, true)?,
            None => match self.damping {
                DampingChoice::Viscoelastic | DampingChoice::Linear => 0.5 * spec.damping_parameter,
                DampingChoice::Tsuji | DampingChoice::None => 0.0,
            },
        };
        // Build it once: the models' own limits, with their names.
        spec.law()?;
        Ok(spec)
    }

    /// `Kn`, and Mindlin's `Kt` where the stiffness is a material's.
    fn stiffness(&self) -> Result<(f64, Option<f64>), SimError> {
        match (self.kn, self.youngs_modulus, self.poisson_ratio) {
            (Some(kn), None, None) => Ok((checked("kn", kn, false)?, None)),
            (None, Some(e), Some(nu)) => {
                if self.normal != NormalChoice::Hertz {
                    return Err(refuse(
                        "youngs_modulus",
                        e,
                        "Young's modulus gives the stiffness of Hertz contacts (normal = \
                         \"hertz\"); give kn for hooke",
                    ));
                }
                checked("youngs_modulus", e, false)?;
                if !(nu.is_finite() && (0.0..0.5).contains(&nu)) {
                    return Err(refuse("poisson_ratio", nu, "must be in [0, 0.5)"));
                }
                let m = MaterialParameters::new(e, nu, 0.0)?;
                Ok((m.hertz_kn(), Some(m.mindlin_kt())))
            }
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => Err(SimError::Invalid(
                "material.kn with material.youngs_modulus or poisson_ratio: give the stiffness \
                 one way"
                    .into(),
            )),
            (None, Some(_), None) => Err(SimError::Invalid(
                "material.youngs_modulus needs material.poisson_ratio".into(),
            )),
            (None, None, Some(_)) => Err(SimError::Invalid(
                "material.poisson_ratio needs material.youngs_modulus".into(),
            )),
            (None, None, None) => Err(SimError::Invalid(
                "material.kn (or youngs_modulus and poisson_ratio) is required".into(),
            )),
        }
    }

    /// The normal damping's parameter as given (0 where a restitution will set it).
    fn damping_parameter(&self) -> Result<f64, SimError> {
        let calibrated = self.restitution.is_some();
        let wrong = |key: &str, value: f64, takes: &str| {
            Err(refuse(
                key,
                value,
                &format!("damping = \"{}\" takes {takes}", self.damping),
            ))
        };
        match (self.damping, self.gamma_n, self.alpha) {
            (DampingChoice::None, Some(g), _) => wrong("gamma_n", g, "no parameter"),
            (DampingChoice::None, _, Some(a)) => wrong("alpha", a, "no parameter"),
            (DampingChoice::None, None, None) if calibrated => Err(SimError::Invalid(
                "material.restitution needs a damping model (damping = \"viscoelastic\", \
                 \"tsuji\" or \"linear\"), not \"none\""
                    .into(),
            )),
            (DampingChoice::None, None, None) => Ok(0.0),
            (DampingChoice::Tsuji, Some(g), _) => wrong("gamma_n", g, "alpha (or restitution)"),
            (DampingChoice::Tsuji, None, a) => self.given_or_calibrated("alpha", a),
            (_, _, Some(a)) => wrong("alpha", a, "gamma_n (or restitution)"),
            (_, g, None) => self.given_or_calibrated("gamma_n", g),
        }
    }

    fn given_or_calibrated(&self, key: &str, value: Option<f64>) -> Result<f64, SimError> {
        match (value, self.restitution) {
            (Some(v), None) => checked(key, v, true),
            (None, Some(_)) => Ok(0.0),
            (Some(v), Some(e)) => Err(SimError::Invalid(format!(
                "material.{key} = {v} with material.restitution = {e}: give the damping one way"
            ))),
            (None, None) => Err(SimError::Invalid(format!(
                "material.{key} (or material.restitution) is required with damping = \"{}\"",
                self.damping
            ))),
        }
    }
}

/// The `[cell]` table. Unknown keys are refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSpec {
    /// The confining pressure (compression positive): the target of the pressure control, or
    /// the load on the top wall. Required, positive.
    pub pressure: f64,
    /// Between rough walls: the thickness of the layer of grains glued into each wall (grains
    /// whose centres lie within it of the cell's bottom or top). Default: the largest grain
    /// diameter (one layer); at least that, and under a quarter of the prepared cell's height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_thickness: Option<f64>,
    /// Between rough walls: the top wall's mass over that of its grains. Default 10 (the
    /// paper's); positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_mass_ratio: Option<f64>,
    /// Between rough walls in steady shear: the drag on the top wall's vertical motion, in
    /// units of the inverse time scale `sqrt(P / rho) / d`. Default 3; finite, at least 0.
    /// (The transient's is its `[protocol]` table's `wall_drag`.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_drag: Option<f64>,
    /// Between rough walls in steady shear: the measured middle layer, a fraction of the gap.
    /// Default 0.3; in (0, 1]. (The transient's is its `[protocol]` table's
    /// `layer_fraction`.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer_fraction: Option<f64>,
    /// At constant volume (`boundary = "lees-edwards-constant-volume"`): the solid fraction
    /// held, the prepared packing brought to it first. Default: the prepared packing's own (at
    /// `pressure`); in [0.01, pi / sqrt(18)].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solid_fraction: Option<f64>,
}

/// The top wall's mass over that of its grains where a scene does not say (the paper's ten).
pub const WALL_MASS_RATIO: f64 = 10.0;

/// The drag on the top wall's vertical motion in steady shear where a scene does not say, in
/// units of the inverse time scale: the value the walls runs have used since they were built
/// (a choice, not tuned or derived here).
pub const WALL_DRAG: f64 = 3.0;

/// The measured middle layer of a steady shear between walls where a scene does not say, a
/// fraction of the gap: the middle 30% the walls runs have always measured (a choice, as the
/// transient's default).
pub const WALL_LAYER_FRACTION: f64 = 0.3;

impl CellSpec {
    /// Check the pressure (finite, positive, normal), the wall thickness (at least the largest
    /// diameter `largest`; the cell's height is checked when the walls are attached) and the
    /// mass ratio (finite, positive).
    pub fn validate(&self, largest: f64) -> Result<(), SimError> {
        let p = self.pressure;
        if !(p.is_finite() && p >= f64::MIN_POSITIVE) {
            return Err(SimError::Invalid(format!(
                "cell.pressure = {p}: the confining pressure must be finite and positive"
            )));
        }
        if let Some(t) = self.wall_thickness
            && !(t.is_finite() && t >= largest)
        {
            return Err(SimError::Invalid(format!(
                "cell.wall_thickness = {t}: must be finite and at least the largest grain \
                 diameter, {largest}"
            )));
        }
        if let Some(r) = self.wall_mass_ratio
            && !(r.is_finite() && r >= f64::MIN_POSITIVE)
        {
            return Err(SimError::Invalid(format!(
                "cell.wall_mass_ratio = {r}: the top wall's mass over its grains' must be \
                 finite and positive"
            )));
        }
        if let Some(drag) = self.wall_drag
            && !(drag.is_finite() && drag >= 0.0)
        {
            return Err(SimError::Invalid(format!(
                "cell.wall_drag = {drag}: a damping rate must be finite and at least 0"
            )));
        }
        if let Some(f) = self.layer_fraction
            && !(f > 0.0 && f <= 1.0)
        {
            return Err(SimError::Invalid(format!(
                "cell.layer_fraction = {f}: the measured layer's share of the gap must lie in \
                 (0, 1]"
            )));
        }
        if let Some(phi) = self.solid_fraction {
            crate::protocol::prepare::check_solid_fraction(phi)?;
        }
        Ok(())
    }
}

/// The scene's materials: one `[material]` table, or several `[[material]]` tables, each
/// named (the first is the one grains are made of where `grains.materials` does not say).
#[derive(Debug, Clone, PartialEq)]
pub enum Materials {
    /// One `[material]` table.
    One(Material),
    /// `[[material]]` tables.
    Many(Vec<Material>),
}

impl Materials {
    /// The tables, in the scene's order.
    pub fn list(&self) -> &[Material] {
        match self {
            Materials::One(m) => std::slice::from_ref(m),
            Materials::Many(m) => m,
        }
    }
}

impl Serialize for Materials {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Materials::One(m) => m.serialize(s),
            Materials::Many(m) => m.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Materials {
    fn deserialize<De: serde::Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        struct Tables;
        impl<'de> serde::de::Visitor<'de> for Tables {
            type Value = Materials;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [material] table or [[material]] tables")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Materials, A::Error> {
                Material::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(Materials::One)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<Materials, A::Error> {
                Vec::<Material>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))
                    .map(Materials::Many)
            }
        }
        d.deserialize_any(Tables)
    }
}

/// The law between two materials of one law's models (`a` and `b` as [`Material::law`] gives
/// them): LAMMPS `pair granular`'s mixing, the stiffnesses as springs in series (`Kn` and `Kt`
/// the harmonic means, as `1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b` gives them), the damping
/// parameters and the friction geometric means. A material with itself keeps its own numbers.
pub fn mixed(a: &LawSpec, b: &LawSpec) -> LawSpec {
    if a == b {
        return *a;
    }
    let series = |x: f64, y: f64| 2.0 * x * y / (x + y);
    let geometric = |x: f64, y: f64| (x * y).sqrt();
    LawSpec {
        kn: series(a.kn, b.kn),
        kt: series(a.kt, b.kt),
        damping_parameter: geometric(a.damping_parameter, b.damping_parameter),
        gamma_t: geometric(a.gamma_t, b.gamma_t),
        friction: geometric(a.friction, b.friction),
        ..*a
    }
}

/// The most materials a scene may have.
pub const MAX_MATERIALS: usize = 64;

/// The material of each class of `sizes` by `grains.materials`' names (`laws` the materials'
/// own, in the order of `list`): empty where every grain is of the first material. Several
/// materials need one law's models (the step runs one compiled law) and names to assign them.
pub fn class_materials(
    list: &[Material],
    laws: &[LawSpec],
    sizes: &crate::state::sizes::Sizes,
) -> Result<Vec<usize>, SimError> {
    let names = match sizes {
        crate::state::sizes::Sizes::Mixture { materials, .. } => materials.as_deref(),
        _ => None,
    };
    if list.len() > MAX_MATERIALS {
        return Err(SimError::Invalid(format!(
            "{} [[material]] tables: at most {MAX_MATERIALS} (the step keeps a law for each pair)",
            list.len()
        )));
    }
    if list.len() > 1 {
        let models = |l: &LawSpec| (l.normal, l.damping, l.tangential, l.attraction, l.frame);
        if let Some(k) = laws.iter().position(|l| models(l) != models(&laws[0])) {
            return Err(SimError::Invalid(format!(
                "material {:?} has other models than material {:?}: the materials of a scene \
                 share normal, damping, tangential, attraction and frame (their numbers may \
                 differ)",
                list[k].name.as_deref().unwrap_or("?"),
                list[0].name.as_deref().unwrap_or("?")
            )));
        }
        for (k, m) in list.iter().enumerate() {
            match &m.name {
                None => {
                    return Err(SimError::Invalid(format!(
                        "[[material]] number {} has no name: with several materials each is \
                         named, for grains.materials",
                        k + 1
                    )));
                }
                Some(name) if list[..k].iter().any(|o| o.name.as_ref() == Some(name)) => {
                    return Err(SimError::Invalid(format!(
                        "material.name = {name:?} is given twice"
                    )));
                }
                Some(_) => {}
            }
        }
        if names.is_none() {
            return Err(SimError::Invalid(
                "several [[material]] tables, and no grains.materials to say which class is \
                 made of which (a mixture's classes each name one)"
                    .into(),
            ));
        }
    }
    let Some(names) = names else {
        return Ok(Vec::new());
    };
    names
        .iter()
        .map(|name| {
            list.iter()
                .position(|m| m.name.as_deref() == Some(name.as_str()))
                .or_else(|| (list.len() == 1 && list[0].name.is_none()).then_some(0))
                .ok_or_else(|| {
                    let known: Vec<&str> = list.iter().filter_map(|m| m.name.as_deref()).collect();
                    SimError::Invalid(format!(
                        "grains.materials names {name:?}, which no [[material]] is (known: {})",
                        known.join(", ")
                    ))
                })
        })
        .collect()
}

/// The mixture's density, the solid-volume average of its classes' materials' `densities`
/// (with one material, its density): the density in the inertial number and the time scale.
pub fn mean_density(
    sizes: &crate::state::sizes::Sizes,
    class_materials: &[usize],
    densities: &[f64],
) -> f64 {
    let crate::state::sizes::Sizes::Mixture {
        diameters,
        fractions,
        by,
        ..
    } = sizes
    else {
        return densities[0];
    };
    if class_materials.is_empty() || densities.len() == 1 {
        return densities[0];
    }
    let volume = |k: usize| match by {
        crate::state::sizes::Basis::Number => fractions[k] * diameters[k].powi(3),
        crate::state::sizes::Basis::Volume => fractions[k],
    };
    let total: f64 = (0..diameters.len()).map(volume).sum();
    (0..diameters.len())
        .map(|k| volume(k) * densities[class_materials[k]])
        .sum::<f64>()
        / total
}
