//! The controls on the step: pressure control of the cell (Lees-Edwards), global damping,
//! and the rough walls (docs/physics.md §3): attaching them, their speed, their grains' motion.

use super::*;

impl Simulation {
    /// The pressure control, if any.
    pub fn pressure_control(&self) -> Option<PressureControl> {
        self.pressure_control
    }

    /// Switch the pressure control on (a finite positive target, a finite rate >= 0) or off.
    /// Refused between walls, where the top wall carries the pressure.
    pub fn set_pressure_control(
        &mut self,
        control: Option<PressureControl>,
    ) -> Result<(), SimError> {
        if let Some(c) = &control {
            if self.boundary != Boundary::LeesEdwards {
                return Err(SimError::Invalid(
                    "pressure control with walls: the top wall carries the pressure".into(),
                ));
            }
            granular_core::positive("pressure target", c.target)?;
            granular_core::non_negative("pressure control rate", c.rate)?;
            check_max_strain("pressure control max_strain", c.max_strain)?;
        }
        self.pressure_control = control;
        Ok(())
    }

    /// The global damping rate `alpha` (1/time).
    pub fn global_damping(&self) -> f64 {
        self.global_damping
    }

    /// Damp peculiar velocities and spins as `exp(-alpha t)` (0 switches it off); `alpha`
    /// finite and >= 0.
    pub fn set_global_damping(&mut self, alpha: f64) -> Result<(), SimError> {
        granular_core::non_negative("global damping", alpha)?;
        self.global_damping = alpha;
        Ok(())
    }

    /// The drag rate `alpha_w` on the top wall's vertical motion (finite, >= 0).
    pub fn set_wall_drag(&mut self, drag: f64) -> Result<(), SimError> {
        granular_core::non_negative("wall drag", drag)?;
        let Boundary::Walls(walls) = &mut self.boundary else {
            return Err(SimError::Invalid("wall drag without walls".into()));
        };
        walls.drag = drag;
        Ok(())
    }

    /// Shear the Lees-Edwards images at `rate` (finite), with the grains' velocities kept as
    /// they are or relative to the mean flow. Refused between walls, whose speed sets the
    /// rate ([`Simulation::set_wall_speed`]).
    pub fn set_shear_rate(&mut self, rate: f64, velocities: Velocities) -> Result<(), SimError> {
        if !rate.is_finite() {
            return Err(SimError::Invalid(format!(
                "shear rate {rate} must be finite"
            )));
        }
        if self.boundary != Boundary::LeesEdwards {
            return Err(SimError::Invalid(
                "a shear rate between walls: set the wall speed instead".into(),
            ));
        }
        match velocities {
            Velocities::AsTheyAre => self.cell.shear_rate = rate,
            Velocities::RelativeToFlow => {
                let g = &mut self.grains;
                let peculiar: Vec<Vector> = g
                    .velocity
                    .iter()
                    .zip(&g.position)
                    .map(|(v, p)| v - self.cell.streaming_velocity(p.y))
                    .collect();
                self.cell.shear_rate = rate;
                for ((v, p), w) in g.velocity.iter_mut().zip(&g.position).zip(peculiar) {
                    *v = w + self.cell.streaming_velocity(p.y);
                }
            }
        }
        Ok(())
    }

    /// The strain the control applies over this step: the pressure error read at the step's
    /// start (contact stress of the last evaluation, the velocities of the step's start) times
    /// `rate dt`, limited to the control's `max_strain` per step.
    pub(super) fn control_strain(&self, control: &PressureControl) -> Result<f64, SimError> {
        let stress = self.stress();
        let pressure = match control.confinement {
            Confinement::Isotropic => stress.trace() / 3.0,
            Confinement::Normal => stress[(1, 1)],
        };
        if !pressure.is_finite() {
            return Err(SimError::NonFinite {
                what: "pressure",
                grain: 0,
                step: self.steps as usize,
            });
        }
        Ok(
            (control.rate * (pressure - control.target) / control.target * self.dt)
                .clamp(-control.max_strain, control.max_strain),
        )
    }

    /// Strain the cell and the grains' positions isotropically by `strain` (each length times
    /// `1 + strain`), velocities relative to the mean flow kept, between steps: what brings a
    /// packing to a solid fraction (`crate::protocol::prepare::bring_to_solid_fraction`). The
    /// forces are those of the last evaluation until the next step's. The work of the strain is
    /// not booked: the ledger is to be reopened after it. Refused between walls, and for a
    /// strain not finite or beyond `MAX_STRAIN_PER_STEP` (0.01) either way.
    pub fn strain_isotropically(&mut self, strain: f64) -> Result<(), SimError> {
        if self.boundary != Boundary::LeesEdwards {
            return Err(SimError::Invalid(
                "an isotropic strain with walls: the walls bound the cell in y".into(),
            ));
        }
        if !(strain.is_finite() && strain.abs() <= MAX_STRAIN_PER_STEP) {
            return Err(SimError::Invalid(format!(
                "isotropic strain {strain}: at most {MAX_STRAIN_PER_STEP} a step either way"
            )));
        }
        self.form_contact_sums();
        self.strain_cell(strain, Confinement::Isotropic);
        Ok(())
    }

    /// Strain the cell affinely by `strain` along the axes of `confinement`: positions with it,
    /// velocities relative to the mean flow kept. The step applies half its strain before the
    /// drift and half after it (a symmetric splitting), so that the trapezoid of the elastic
    /// normal virials at the step's ends is its work to second order ([`control_work`]).
    pub(super) fn strain_cell(&mut self, strain: f64, confinement: Confinement) {
        let axes = confinement.axes();
        let before = self.cell;
        for &a in axes {
            self.cell.length[a] *= 1.0 + strain;
        }
        strain_grains(&mut self.grains, strain, axes, (before, self.cell));
        self.neighbors.strain(strain);
    }

    /// Global damping over one step (velocities relative to the mean flow, and spins), booked
    /// exactly as the kinetic energy it removes; nothing without it (a rate of zero). Between
    /// walls the top wall's vertical motion is damped alike (it is not in the grains' ledger).
    pub(super) fn damp_globally(&mut self) {
        if self.global_damping <= 0.0 {
            return;
        }
        let factor = (-self.global_damping * self.dt).exp();
        let before = self.kinetic_energy();
        for i in 0..self.free() {
            let flow = self.mean_flow(self.grains.position[i].y);
            self.grains.velocity[i] = flow + (self.grains.velocity[i] - flow) * factor;
            self.grains.angular_velocity[i] *= factor;
        }
        if let Boundary::Walls(walls) = &mut self.boundary {
            walls.top_velocity *= factor;
            set_wall_velocities(
                walls,
                &mut self.grains.velocity,
                &mut self.grains.angular_velocity,
            );
        }
        let after = self.kinetic_energy();
        self.ledger.global_damping += (before.0 + before.1) - (after.0 + after.1);
    }

    /// Replace the Lees-Edwards images in y by rough walls (the cell must be at rest, with no
    /// image offset, and without pressure control): grains whose centres lie within `thickness`
    /// of `y = 0` are glued into the bottom wall, within `thickness` of `y = Ly` into the top
    /// wall; the cell is doubled in y so that nothing meets across it. The walls move at `-+V/2`
    /// with `speed` V, the top wall has ten times the mass of its grains and is pushed by
    /// `pressure`. Histories restart (the grains are renumbered: flowing, bottom, top) and the
    /// ledger is reopened.
    pub fn attach_walls(
        &mut self,
        thickness: f64,
        speed: f64,
        pressure: f64,
    ) -> Result<(), SimError> {
        if self.boundary != Boundary::LeesEdwards
            || self.cell.shear_rate != 0.0
            || self.cell.shear_offset != 0.0
        {
            return Err(SimError::Invalid(
                "walls are attached once, to a cell at rest with no Lees-Edwards offset".into(),
            ));
        }
        if self.pressure_control.is_some() {
            return Err(SimError::Invalid(
                "walls replace the pressure control: switch it off first".into(),
            ));
        }
        let height = self.cell.length.y;
        let largest = self.grains.radius.iter().copied().fold(0.0, f64::max);
        if !(thickness.is_finite() && thickness >= 2.0 * largest && 4.0 * thickness < height) {
            return Err(SimError::Invalid(format!(
                "wall thickness {thickness} must be at least the largest diameter {} and under a \
                 quarter of the cell height {height}",
                2.0 * largest
            )));
        }
        for (name, value) in [("wall speed", speed), ("wall pressure", pressure)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::Invalid(format!(
                    "{name} {value} must be finite and >= 0"
                )));
            }
        }
        let place = |y: f64| {
            if y < thickness {
                1
            } else if y >= height - thickness {
                2
            } else {
                0
            }
        };
        let mut order: Vec<usize> = (0..self.grains.len()).collect();
        order.sort_by_key(|&i| place(self.grains.position[i].y));
        let g = std::mem::take(&mut self.grains);
        self.grains = g.permuted(&order);
        let count = |kind: usize| {
            order
                .iter()
                .filter(|&&i| place(g.position[i].y) == kind)
                .count()
        };
        let (free, bottom) = (count(0), count(1));
        let top_mass = crate::material::WALL_MASS_RATIO
            * self.grains.mass[free + bottom..].iter().sum::<f64>();
        let walls = Walls {
            free,
            top_start: free + bottom,
            speed,
            top_mass,
            top_velocity: 0.0,
            pressure,
            drag: 0.0,
            bottom_surface: thickness,
            top_surface: height - thickness,
            top_force: 0.0,
        };
        self.boundary = Boundary::Walls(walls);
        self.cell.length.y *= 2.0;
        self.kernel.drop_histories();
        self.neighbors.pairs.clear();
        self.rebuild_neighbors();
        set_wall_velocities(
            &walls,
            &mut self.grains.velocity,
            &mut self.grains.angular_velocity,
        );
        self.force = vec![Vector::zeros(); self.grains.len()];
        self.torque = vec![Vector::zeros(); self.grains.len()];
        self.evaluate_forces_at_rest()?;
        self.boundary_power = self.boundary_power_now();
        self.sliding_dissipation = 0.0;
        self.open_ledger();
        Ok(())
    }

    /// Change the walls' relative speed `V` (the step of the transient): the wall grains take
    /// their new velocities at once.
    pub fn set_wall_speed(&mut self, speed: f64) -> Result<(), SimError> {
        let Boundary::Walls(walls) = &mut self.boundary else {
            return Err(SimError::Invalid("no walls to move".into()));
        };
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(SimError::Invalid(format!(
                "wall speed {speed} must be finite and >= 0"
            )));
        }
        walls.speed = speed;
        let walls = *walls;
        set_wall_velocities(
            &walls,
            &mut self.grains.velocity,
            &mut self.grains.angular_velocity,
        );
        self.boundary_power = self.boundary_power_now();
        Ok(())
    }

    /// Make the top wall `ratio` times as heavy as its grains ([`Simulation::attach_walls`]
    /// makes it the paper's ten).
    pub fn set_wall_mass_ratio(&mut self, ratio: f64) -> Result<(), SimError> {
        let Boundary::Walls(walls) = &mut self.boundary else {
            return Err(SimError::Invalid("no walls to weigh".into()));
        };
        if !(ratio.is_finite() && ratio >= f64::MIN_POSITIVE) {
            return Err(SimError::Invalid(format!(
                "wall mass ratio {ratio} must be finite and positive"
            )));
        }
        walls.top_mass = ratio * self.grains.mass[walls.top_start..].iter().sum::<f64>();
        Ok(())
    }

    /// The vertical contact force on the top wall.
    pub(super) fn sum_top_force(&mut self) {
        if let Boundary::Walls(walls) = &mut self.boundary {
            walls.top_force = self.force[walls.top_start..].iter().map(|f| f.y).sum();
        }
    }
}

/// What happens to the grains' velocities when the shear rate changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Velocities {
    /// Kept as they are (in the laboratory frame).
    AsTheyAre,
    /// Kept relative to the mean flow: the peculiar velocities carry over to the new rate.
    RelativeToFlow,
}

/// Which stress the pressure control holds, by straining which axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Confinement {
    /// Mean stress `tr(sigma)/3`, all three axes strained alike (isotropic compression).
    Isotropic,
    /// `sigma_yy`, the cell height alone strained (shear at constant pressure).
    Normal,
}

impl Confinement {
    /// The axes the control strains.
    pub fn axes(self) -> &'static [usize] {
        match self {
            Confinement::Isotropic => &[0, 1, 2],
            Confinement::Normal => &[1],
        }
    }
}

/// The work of the control's strain `s` over one step on the elastic normal forces, booked as
/// boundary work: `-(F_el(X_n) + F_el(X_c)) . delta / 2` summed over the contacts, with
/// `delta` the strain's displacement of each branch: `s/2` of the branch at the step's start
/// `X_n` before the drift and `s/2` of the branch before the second half after it, both written
/// through the branches at the ends, `virial_start` and `virial_end` (the sums of
/// `l_a n_a f_el` over the strained axes). With velocity Verlet's kinetic increment, the
/// trapezoid of the forces at the ends over the drift, this closes the change of the normal
/// elastic energy to `O(dt^3)` a step: the terms left out are `s (F_el(X_n) - F_el(X_c))` and
/// `s^2 F_el` times the drift. Tangential and viscous forces do no work on the strain: the
/// springs and the dashpots see the grains' velocities, which the strain does not change.
pub(super) fn control_work(strain: f64, virial_start: f64, virial_end: f64) -> f64 {
    let half = 1.0 + 0.5 * strain;
    -0.25 * strain * ((1.0 + half) * virial_start + virial_end * (1.0 + 1.0 / half) / half)
}

/// Pressure control: the cell is strained at the rate `rate (P - P_target) / P_target`
/// (first-order relaxation, time scale 1/rate), positions affinely with it; peculiar velocities
/// are kept. Its work on the elastic normal forces (`control_work`) is booked as boundary
/// work.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PressureControl {
    /// Target pressure (compression positive).
    pub target: f64,
    /// Relaxation rate (1/time).
    pub rate: f64,
    /// Which stress and axes.
    pub confinement: Confinement,
    /// The most strain a step may apply, so that overlaps change smoothly: a fraction of the
    /// grains' overlap relative to their size ([`crate::presets::Preset::control_strain_limit`]
    /// for the protocols). 1e-4 in checkpoints written before it was kept.
    #[serde(default = "default_max_strain")]
    pub max_strain: f64,
}

fn default_max_strain() -> f64 {
    1e-4
}

/// The largest strain per step a pressure control may be given: beyond a few percent a step the
/// affine jump is no longer small against the overlaps, and at 1 a compression would invert the
/// cell.
pub const MAX_STRAIN_PER_STEP: f64 = 0.01;

/// Check a control's `max_strain`: positive and at most [`MAX_STRAIN_PER_STEP`].
pub(super) fn check_max_strain(name: &'static str, value: f64) -> Result<(), SimError> {
    granular_core::positive(name, value)?;
    if value > MAX_STRAIN_PER_STEP {
        return Err(SimError::Invalid(format!(
            "{name} = {value}: at most {MAX_STRAIN_PER_STEP} a step"
        )));
    }
    Ok(())
}

/// Wall grains move with their wall and do not spin.
pub(super) fn set_wall_velocities(walls: &Walls, velocity: &mut [Vector], spin: &mut [Vector]) {
    for i in walls.free..velocity.len() {
        velocity[i] = walls.velocity(i);
        spin[i] = Vector::zeros();
    }
}

/// [`Simulation::strain_cell`]'s pass over the grains:
/// positions strained along `axes`, velocities relative to the mean flow of the cell `before`
/// kept in the cell `after`.
fn strain_grains(
    g: &mut Grains,
    strain: f64,
    axes: &[usize],
    (before, after): (ShearCell, ShearCell),
) {
    let chunk = |(position, velocity): (&mut [Vector], &mut [Vector])| {
        for (p, v) in position.iter_mut().zip(velocity) {
            let peculiar = *v - before.streaming_velocity(p.y);
            for &a in axes {
                p[a] *= 1.0 + strain;
            }
            *v = peculiar + after.streaming_velocity(p.y);
        }
    };
    if on_the_caller(g.len()) {
        chunk((&mut g.position, &mut g.velocity));
    } else {
        g.position
            .par_chunks_mut(GRAIN_CHUNK)
            .zip(g.velocity.par_chunks_mut(GRAIN_CHUNK))
            .for_each(chunk);
    }
}
