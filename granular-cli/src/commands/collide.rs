//! `granular collide`: binary collisions of a law composed from flags or a preset.

use crate::args::*;
use crate::error::{Error, invalid};
use granular_core::{ContactLaw, DampingModel, NormalModel, RestitutionTarget, TangentialModel};
use granular_sim::SimError;
use granular_sim::law_choice::{
    AttractionChoice, DampingChoice, FrameChoice, LawSpec, LawVisitor, NormalChoice,
    TangentialChoice,
};
use granular_sim::presets::{Preset, PresetName};
use granular_sim::protocol::collide::{Collision, CollisionReport, Partner, TimeStep, collide};

#[derive(clap::Args)]
pub(crate) struct CollideArgs {
    /// Take the law and grains of these presets (comma list of ds1, ds2, ds3); other flags
    /// override them.
    #[arg(long, value_delimiter = ',', value_parser = named::<PresetName>(), default_value = "ds1")]
    pub(crate) preset: Vec<PresetName>,
    /// Diameter of grain 1 (default: the preset's small diameter).
    #[arg(long)]
    d1: Option<f64>,
    /// Diameter of grain 2 (default: the preset's small diameter).
    #[arg(long)]
    d2: Option<f64>,
    /// Grain density (default: the preset's).
    #[arg(long)]
    pub(crate) density: Option<f64>,
    /// Hit a flat wall of infinite mass instead of grain 2.
    #[arg(long)]
    pub(crate) wall: bool,
    /// Normal model.
    #[arg(long, value_parser = named::<NormalChoice>(), default_value = "hertz")]
    pub(crate) normal: NormalChoice,
    /// Damping model.
    #[arg(long, value_parser = named::<DampingChoice>(), default_value = "viscoelastic")]
    pub(crate) damping: DampingChoice,
    /// Tangential model.
    #[arg(long, value_parser = named::<TangentialChoice>(), default_value = "history")]
    pub(crate) tangential: TangentialChoice,
    /// Normal stiffness Kn (LAMMPS convention).
    #[arg(long)]
    pub(crate) kn: Option<f64>,
    /// Tangential stiffness Kt (default 2/7 Kn).
    #[arg(long)]
    pub(crate) kt: Option<f64>,
    /// gamma_n (viscoelastic, linear).
    #[arg(long)]
    pub(crate) gamma_n: Option<f64>,
    /// alpha of Tsuji damping.
    #[arg(long)]
    pub(crate) alpha: Option<f64>,
    /// gamma_t.
    #[arg(long)]
    pub(crate) gamma_t: Option<f64>,
    /// Grain friction mu_p.
    #[arg(long)]
    pub(crate) mu_p: Option<f64>,
    /// Set the damping from this restitution of a grain-1/grain-2 pair at --v-ref.
    #[arg(long)]
    pub(crate) restitution: Option<f64>,
    /// Reference impact speed of --restitution.
    #[arg(long, default_value_t = 0.1)]
    pub(crate) v_ref: f64,
    /// Normal impact speeds (comma list).
    #[arg(long, value_delimiter = ',', default_value = "0.01,0.1,1")]
    pub(crate) vn: Vec<f64>,
    /// Tangential impact speeds at the contact point (comma list).
    #[arg(long, value_delimiter = ',', default_value = "0")]
    pub(crate) vt: Vec<f64>,
    /// Absolute time step.
    #[arg(long, conflicts_with = "dt_fraction")]
    pub(crate) dt: Option<f64>,
    /// Time step as a fraction of the elastic contact time at each impact speed.
    #[arg(long, default_value_t = 0.01)]
    pub(crate) dt_fraction: f64,
    /// Whether the damped normal force may pull before separation (clamp: LAMMPS limit_damping).
    #[arg(long, value_parser = named::<AttractionChoice>(), default_value = "clamp")]
    pub(crate) attraction: AttractionChoice,
    /// How the history is carried into a new tangent plane.
    #[arg(long, value_parser = named::<FrameChoice>(), default_value = "project")]
    pub(crate) frame: FrameChoice,
    /// Also run at dt/2 and report Richardson-extrapolated e_n and duration.
    #[arg(long)]
    pub(crate) extrapolate: bool,
    /// One JSON object per impact.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) struct Impacts<'a> {
    collisions: &'a [Collision],
    extrapolate: bool,
}

impl LawVisitor for Impacts<'_> {
    type Output = Vec<(CollisionReport, Option<(f64, f64)>)>;
    fn visit<N: NormalModel, D: DampingModel, T: TangentialModel>(
        self,
        law: ContactLaw<N, D, T>,
    ) -> Result<Self::Output, SimError> {
        let mut out = Vec::with_capacity(self.collisions.len());
        for collision in self.collisions {
            let report = collide(law, collision)?;
            let extrapolated = if self.extrapolate {
                let halved = Collision {
                    time_step: TimeStep::Absolute(0.5 * report.dt),
                    ..*collision
                };
                let fine = collide(law, &halved)?;
                Some((
                    (4.0 * fine.e_n - report.e_n) / 3.0,
                    (4.0 * fine.contact_duration - report.contact_duration) / 3.0,
                ))
            } else {
                None
            };
            out.push((report, extrapolated));
        }
        Ok(out)
    }
}

pub(crate) fn run_collide(args: &CollideArgs) -> Result<(), Error> {
    let presets = args
        .preset
        .iter()
        .map(|name| Preset::new(*name))
        .collect::<Result<Vec<_>, _>>()?;
    for preset in presets {
        run_preset(args, preset)?;
    }
    Ok(())
}

/// The colliding pair's grains: the flags' or the preset's.
#[derive(Debug, Clone, Copy)]
struct PairGrains {
    d1: f64,
    d2: f64,
    density: f64,
}

impl PairGrains {
    fn of(args: &CollideArgs, preset: &Preset) -> Self {
        Self {
            d1: args.d1.unwrap_or(preset.small_diameter),
            d2: args.d2.unwrap_or(preset.small_diameter),
            density: args.density.unwrap_or(preset.density),
        }
    }

    /// Effective mass and radius of the pair (the grain's own against a wall).
    fn effective(&self, wall: bool) -> RestitutionPair {
        let mass = |d: f64| self.density * std::f64::consts::PI * d * d * d / 6.0;
        let (d1, d2) = (self.d1, self.d2);
        if wall {
            RestitutionPair {
                mass: mass(d1),
                radius: 0.5 * d1,
            }
        } else {
            RestitutionPair {
                mass: mass(d1) * mass(d2) / (mass(d1) + mass(d2)),
                radius: 0.25 * d1 * d2 / (d1 + d2),
            }
        }
    }
}

/// Effective mass and radius of a pair.
#[derive(Debug, Clone, Copy)]
struct RestitutionPair {
    mass: f64,
    radius: f64,
}

/// The law the flags compose, over the preset's parameters.
fn law_spec(args: &CollideArgs, preset: &Preset, grains: PairGrains) -> Result<LawSpec, Error> {
    let p = preset.law;
    let kn = args.kn.unwrap_or(p.kn);
    let damping_parameter = match args.damping {
        DampingChoice::Tsuji => match (args.alpha, args.restitution) {
            (Some(alpha), _) => alpha,
            (None, Some(_)) => 0.0,
            (None, None) => {
                return Err(invalid("--damping tsuji needs --alpha or --restitution"));
            }
        },
        _ => args.gamma_n.unwrap_or(p.damping_parameter),
    };
    let pair = grains.effective(args.wall);
    Ok(LawSpec {
        normal: args.normal,
        damping: args.damping,
        tangential: args.tangential,
        kn,
        kt: args
            .kt
            .unwrap_or(granular_core::LammpsParameters::default_kt(kn)),
        damping_parameter,
        gamma_t: args.gamma_t.unwrap_or(p.gamma_t),
        friction: args.mu_p.unwrap_or(p.friction),
        attraction: args.attraction,
        frame: args.frame,
        restitution: args.restitution.map(|e| RestitutionTarget {
            restitution: e,
            impact_speed: args.v_ref,
            effective_mass: pair.mass,
            effective_radius: pair.radius,
        }),
    })
}

/// One collision for every pair of the normal and tangential speeds asked for.
fn collisions(args: &CollideArgs, grains: PairGrains) -> Vec<Collision> {
    let time_step = match args.dt {
        Some(dt) => TimeStep::Absolute(dt),
        None => TimeStep::FractionOfContact(args.dt_fraction),
    };
    let partner = if args.wall {
        Partner::Wall
    } else {
        Partner::Sphere
    };
    let mut collisions = Vec::new();
    for &vn in &args.vn {
        for &vt in &args.vt {
            collisions.push(Collision {
                diameter_1: grains.d1,
                diameter_2: grains.d2,
                density: grains.density,
                density_2: None,
                partner,
                normal_speed: vn,
                tangential_speed: vt,
                time_step,
            });
        }
    }
    collisions
}

pub(crate) fn run_preset(args: &CollideArgs, preset: Preset) -> Result<(), Error> {
    let grains = PairGrains::of(args, &preset);
    let PairGrains { d1, d2, density } = grains;
    let spec = law_spec(args, &preset, grains)?;
    let collisions = collisions(args, grains);
    let reports = spec.visit(Impacts {
        collisions: &collisions,
        extrapolate: args.extrapolate,
    })?;
    if args.json {
        for (report, extrapolated) in &reports {
            let mut value =
                serde_json::to_value(report).map_err(|e| SimError::Invalid(e.to_string()))?;
            if let Some(object) = value.as_object_mut() {
                object.insert("preset".into(), preset.label().into());
                if let Some((e_n, duration)) = extrapolated {
                    object.insert("e_n_extrapolated".into(), (*e_n).into());
                    object.insert("contact_duration_extrapolated".into(), (*duration).into());
                }
            }
            println!("{value}");
        }
    } else {
        println!(
            "# preset {} | {:?} + {:?} + {:?} | attraction {:?} | d1 {d1} d2 {d2} density {density}{}",
            preset.label(),
            spec.normal,
            spec.damping,
            spec.tangential,
            spec.attraction,
            if args.wall { " | against a wall" } else { "" }
        );
        print_table(reports.iter().map(|(r, _)| r));
    }
    Ok(())
}

/// The impacts as a table: a header line, one line each.
fn print_table<'a>(reports: impl Iterator<Item = &'a CollisionReport>) {
    println!(
        "{:>9} {:>9} {:>9} {:>9} {:>12} {:>12} {:>11} {:>11} {:>11} {:>10}",
        "v_n",
        "v_t",
        "e_n",
        "e_t",
        "duration",
        "max_overlap",
        "viscous_n",
        "viscous_t",
        "sliding",
        "residual%"
    );
    for r in reports {
        println!(
            "{:>9.4} {:>9.4} {:>9.5} {:>9} {:>12.5e} {:>12.5e} {:>11.4e} {:>11.4e} {:>11.4e} {:>10.2e}",
            r.v_n,
            r.v_t,
            r.e_n,
            r.e_t.map_or("-".to_string(), |e| format!("{e:.5}")),
            r.contact_duration,
            r.max_overlap,
            r.normal_viscous,
            r.tangential_viscous,
            r.coulomb_sliding,
            100.0 * r.residual_fraction
        );
    }
}

/// A collide scene's table ([`granular_sim::protocol::collision_table`]): printed, a table
/// for each pair of grains (one JSON object an impact with `json`), and written into `out`
/// beside the resolved scene as `collisions.csv` (one row an impact, the scene's identity in
/// the last column).
pub(crate) fn scene_table(
    scene: &granular_sim::io::scene::Scene,
    spec: &granular_sim::protocol::collision_table::TableSpec,
    out: &std::path::Path,
    json: bool,
) -> Result<(), Error> {
    use granular_sim::protocol::collision_table::{TableGrain, collision_table};
    let preset = scene.setup()?;
    let rows = collision_table(&preset, spec)?;
    let names: Vec<String> = match &scene.material {
        Some(materials) => materials
            .list()
            .iter()
            .enumerate()
            .map(|(k, m)| m.name.clone().unwrap_or_else(|| format!("material {k}")))
            .collect(),
        None => vec![preset.label().to_string()],
    };
    let name = |g: &TableGrain| names.get(g.material).cloned().unwrap_or_default();
    let identity = scene.identity()?;
    let mut writer = csv::Writer::from_writer(Vec::new());
    let csv_error = |e: csv::Error| SimError::Invalid(e.to_string());
    writer
        .write_record([
            "d_1",
            "material_1",
            "density_1",
            "d_2",
            "material_2",
            "density_2",
            "v_n",
            "v_t",
            "e_n",
            "e_t",
            "contact_duration",
            "max_overlap",
            "normal_viscous",
            "tangential_viscous",
            "coulomb_sliding",
            "dissipated",
            "kinetic_before",
            "residual_fraction",
            "dt",
            "steps",
        ])
        .map_err(csv_error)?;
    for row in &rows {
        let r = &row.report;
        let (d_2, material_2, density_2) = match &row.grain_2 {
            Some(g) => (g.diameter.to_string(), name(g), g.density.to_string()),
            None => (String::new(), "wall".to_string(), String::new()),
        };
        writer
            .write_record([
                row.grain_1.diameter.to_string(),
                name(&row.grain_1),
                row.grain_1.density.to_string(),
                d_2,
                material_2,
                density_2,
                r.v_n.to_string(),
                r.v_t.to_string(),
                r.e_n.to_string(),
                r.e_t.map_or(String::new(), |e| e.to_string()),
                r.contact_duration.to_string(),
                r.max_overlap.to_string(),
                r.normal_viscous.to_string(),
                r.tangential_viscous.to_string(),
                r.coulomb_sliding.to_string(),
                r.dissipated.to_string(),
                r.kinetic_before.to_string(),
                r.residual_fraction.to_string(),
                r.dt.to_string(),
                r.steps.to_string(),
            ])
            .map_err(csv_error)?;
    }
    let text = String::from_utf8(
        writer
            .into_inner()
            .map_err(|e| SimError::Invalid(e.to_string()))?,
    )
    .map_err(|e| SimError::Invalid(e.to_string()))?;
    crate::commands::shear::write_file(
        out,
        "collisions.csv",
        &crate::report::with_scene_column(&text, &identity),
    )?;
    if json {
        for row in &rows {
            let mut value =
                serde_json::to_value(row.report).map_err(|e| SimError::Invalid(e.to_string()))?;
            if let Some(object) = value.as_object_mut() {
                object.insert("grain_1".into(), serde_json::json!(row.grain_1));
                object.insert("grain_2".into(), serde_json::json!(row.grain_2));
                object.insert("scene".into(), identity.clone().into());
            }
            println!("{value}");
        }
        return Ok(());
    }
    println!(
        "# scene {identity} | {} | {}",
        preset.label(),
        preset.law_name()
    );
    let mut start = 0;
    while start < rows.len() {
        let (g1, g2) = (rows[start].grain_1, rows[start].grain_2);
        let end = start
            + rows[start..]
                .iter()
                .take_while(|r| r.grain_1 == g1 && r.grain_2 == g2)
                .count();
        let partner = match &g2 {
            Some(g) => format!("d {} ({}, density {})", g.diameter, name(g), g.density),
            None => "a flat wall".to_string(),
        };
        println!(
            "# d {} ({}, density {}) against {partner}",
            g1.diameter,
            name(&g1),
            g1.density
        );
        print_table(rows[start..end].iter().map(|r| &r.report));
        start = end;
    }
    Ok(())
}
