//! The velocity-Verlet step as named stages (docs/architecture.md, "The step"): a plan of what
//! the step books and controls, decided at its start, then the stages in order. Each stage is
//! the arithmetic it was when the step was one function, in the same order (the golden
//! digests pin it).

use super::*;

/// What a step does beside the integration, decided at its start.
#[derive(Debug, Clone, Copy)]
struct StepPlan {
    /// Whether it books the ledger: on, and the last evaluation booked the contacts the first
    /// half needs (on without them, the ledger opens at the step's end).
    booking: bool,
    /// The cell's area normal to y at the step's start: the top wall's load is its pressure
    /// over it, at both half kicks.
    wall_area: f64,
}

/// The pressure control's part of one step: the strain, from the pressure at the step's start,
/// half of it before the drift and half after (controls.rs, `control_work`), and the elastic
/// virial at the start, whose trapezoid with the end's is the strain's work.
#[derive(Debug, Clone, Copy)]
struct ControlStep {
    confinement: Confinement,
    strain: f64,
    virial_start: f64,
}

impl Simulation {
    /// One velocity-Verlet step.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.restore_images()?;
        let plan = self.plan_step();
        self.book_first_half(&plan);
        self.walls_first_half(&plan);
        let control = self.plan_control()?;
        self.strain_half(control);
        // The images shear over the step (an offset that wraps moves the pairs' images: the list
        // is rebuilt); grains drift and wrap (crossing y shifts x and v_x). The last
        // evaluation's sums are no longer formed from what the drift packs anew.
        if self.cell.advance(self.dt) {
            self.neighbors.make_due();
        }
        self.stress_pending = false;
        let fused = self.kick_drift_wrap(match control {
            None => Packing::InTheDrift,
            Some(_) => Packing::AfterTheControl,
        })?;
        self.strain_half(control);
        self.refresh_neighbors(fused);
        self.evaluate_pairs(Springs::Advance)?;
        self.book_control_work(&plan, control);
        let sums = self.gather_and_kick()?;
        self.walls_second_half(&plan);
        self.damp_globally();
        self.close_step(&plan, sums);
        Ok(())
    }

    /// What this step books, and the area the walls' load acts on.
    fn plan_step(&self) -> StepPlan {
        StepPlan {
            booking: self.ledger_on && self.contacts_booked,
            wall_area: self.cell.length.x * self.cell.length.z,
        }
    }

    /// The first half of the old forces' work: the contact powers, the sliding power and the
    /// boundary power over half a step (the trapezoid's first half).
    fn book_first_half(&mut self, plan: &StepPlan) {
        if plan.booking {
            let (dt, previous) = (self.dt, self.contacts.ledger);
            self.ledger.add_contact_power(&previous, 0.5 * dt);
            self.sliding_dissipation += 0.5 * dt * self.contacts.sliding_power;
            self.ledger.boundary_work += 0.5 * dt * self.boundary_power;
        }
    }

    /// Half a kick of the top wall with its last load, as a grain's (velocity Verlet).
    fn kick_top_wall(&mut self, plan: &StepPlan) {
        let dt = self.dt;
        if let Boundary::Walls(walls) = &mut self.boundary {
            walls.top_velocity +=
                0.5 * dt * walls.top_acceleration(walls.top_force, plan.wall_area);
        }
    }

    /// The top wall's first half kick and its drift.
    fn walls_first_half(&mut self, plan: &StepPlan) {
        self.kick_top_wall(plan);
        if let Boundary::Walls(walls) = &mut self.boundary {
            walls.top_surface += walls.top_velocity * self.dt;
        }
    }

    /// The top wall's second half kick with its new load, and every wall grain at its wall's
    /// velocity.
    fn walls_second_half(&mut self, plan: &StepPlan) {
        self.kick_top_wall(plan);
        if let Boundary::Walls(walls) = &self.boundary {
            set_wall_velocities(
                walls,
                &mut self.grains.velocity,
                &mut self.grains.angular_velocity,
            );
        }
    }

    /// The pressure control's strain this step, from the pressure at its start, and the
    /// elastic virial there; `None` without a control.
    fn plan_control(&self) -> Result<Option<ControlStep>, SimError> {
        let Some(c) = self.pressure_control else {
            return Ok(None);
        };
        Ok(Some(ControlStep {
            confinement: c.confinement,
            strain: self.control_strain(&c)?,
            virial_start: self.elastic_virial(c.confinement),
        }))
    }

    /// Half the control's strain (before the drift, and again after it).
    fn strain_half(&mut self, control: Option<ControlStep>) {
        if let Some(c) = control {
            self.strain_cell(0.5 * c.strain, c.confinement);
        }
    }

    /// The neighbour bookkeeping and the packing for the pair loop (done in the drift's pass
    /// when `fused` holds its largest displacement), and a rebuild (or a sort) when the list is
    /// stale.
    fn refresh_neighbors(&mut self, fused: Option<f64>) {
        let largest = match fused {
            Some(largest) => largest,
            None => self.track_and_pack(),
        };
        self.neighbors.record_shear(self.shear_rate(), self.dt);
        if self.neighbors.stale_given(largest, &self.cell) {
            if self.sort_due() {
                self.sort_grains();
            } else {
                self.rebuild_neighbors();
            }
        }
    }

    /// The control's strain's work (the trapezoid of the elastic virials at the step's ends),
    /// booked as boundary work.
    fn book_control_work(&mut self, plan: &StepPlan, control: Option<ControlStep>) {
        if let (Some(c), true) = (control, plan.booking) {
            let work = control_work(c.strain, c.virial_start, self.elastic_virial(c.confinement));
            self.ledger.boundary_work += work;
            self.pressure_work += work;
        }
    }

    /// The clock, and the ledger's second half (or the ledger opened, where this step was the
    /// first with it on after steps without it).
    fn close_step(&mut self, plan: &StepPlan, sums: Option<GrainSums>) {
        self.time += self.dt;
        self.steps += 1;
        if plan.booking {
            self.book_second_half(sums, self.dt);
        } else if self.ledger_on {
            self.boundary_power = self.boundary_power_now();
            self.open_ledger();
        }
    }

    /// The ledger's second half of the step: the new forces' half of the work, the boundary
    /// power and the kinetic energies (`sums`, when the second kick summed them).
    fn book_second_half(&mut self, sums: Option<GrainSums>, dt: f64) {
        let (translation, rotation) = match sums {
            Some(GrainSums {
                boundary_kinetic,
                translation,
                rotation,
            }) => {
                self.boundary_power =
                    -self.cell.shear_rate * (self.contact_stress()[(1, 0)] + boundary_kinetic);
                (translation, rotation)
            }
            None => {
                self.boundary_power = self.boundary_power_now();
                self.kinetic_energy()
            }
        };
        let current = self.contacts.ledger;
        self.ledger.add_contact_power(&current, 0.5 * dt);
        self.sliding_dissipation += 0.5 * dt * self.contacts.sliding_power;
        self.ledger.boundary_work += 0.5 * dt * self.boundary_power;
        self.ledger.normal_elastic = 0.0;
        self.ledger.tangential_elastic = 0.0;
        self.ledger.add_contact_step(&current);
        self.ledger.kinetic_translation = translation;
        self.ledger.kinetic_rotation = rotation;
    }

    /// The elastic normal virial of the last force evaluation over the axes `confinement`
    /// strains (see [`ContactSums::elastic_virial`]).
    fn elastic_virial(&self, confinement: Confinement) -> f64 {
        confinement
            .axes()
            .iter()
            .map(|&a| self.contacts.elastic_virial[a])
            .sum()
    }
}
