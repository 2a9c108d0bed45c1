//! What the state gives: the mean flow, kinetic energy and stress (Eq. 7 with the kinetic
//! part), coordination without rattlers, the boundary power and the ledger's residual.

use super::*;

impl Simulation {
    /// The mean flow at height `y`: the Lees-Edwards streaming velocity, or the linear profile
    /// between the walls.
    pub fn mean_flow(&self, y: f64) -> Vector {
        self.boundary.mean_flow(&self.cell, y)
    }

    /// Nominal shear rate: the cell's, or `V / H` between walls.
    pub fn shear_rate(&self) -> f64 {
        self.boundary.shear_rate(&self.cell)
    }

    /// Volume of the flowing region: the cell, or `Lx Lz H` between walls.
    pub fn volume(&self) -> f64 {
        self.boundary.volume(&self.cell)
    }

    /// Kinetic energy of the flowing grains, of translation (relative to the streaming velocity
    /// with Lees-Edwards images, in the laboratory between walls) and of rotation.
    pub fn kinetic_energy(&self) -> (f64, f64) {
        let g = &self.grains;
        let translation = chunked_sum(self.free(), |i| {
            0.5 * g.mass[i]
                * (g.velocity[i] - self.boundary.ledger_flow(&self.cell, g.position[i].y))
                    .norm_squared()
        });
        let rotation = chunked_sum(self.free(), |i| {
            0.5 * g.inertia(i) * g.angular_velocity[i].norm_squared()
        });
        (translation, rotation)
    }

    /// `sum m v' (x) v'` over the flowing grains (V times the kinetic stress), `v'` relative to
    /// the mean flow.
    pub fn kinetic_stress(&self) -> Tensor {
        let g = &self.grains;
        (0..self.free())
            .map(|i| {
                let v = g.velocity[i] - self.mean_flow(g.position[i].y);
                v * v.transpose() * g.mass[i]
            })
            .sum()
    }

    /// Stress tensor `(sum l (x) f + sum m v' (x) v') / V` (compression positive), contact part
    /// from the last force evaluation.
    pub fn stress(&self) -> Tensor {
        (self.contact_stress() + self.kinetic_stress()) / self.volume()
    }

    /// Coordination without rattlers: grains with fewer than 2 contacts are removed, with their
    /// contacts, repeatedly until none is left; `2 N_c' / N'` over the rest (0 when none is).
    pub fn coordination_without_rattlers(&self) -> f64 {
        let mut counts = self.contact_counts.clone();
        let mut alive = vec![true; counts.len()];
        let touching: Vec<(usize, usize)> = self
            .neighbors
            .pairs
            .iter()
            .filter(|&&(i, j)| {
                let (d, _, _) = self.cell.minimum_image(
                    &self.grains.position[i as usize],
                    &self.grains.position[j as usize],
                );
                d.norm() < self.grains.radius[i as usize] + self.grains.radius[j as usize]
            })
            .map(|&(i, j)| (i as usize, j as usize))
            .collect();
        loop {
            let mut changed = false;
            for k in 0..counts.len() {
                if alive[k] && counts[k] < 2 {
                    alive[k] = false;
                    changed = true;
                    for &(i, j) in &touching {
                        if i == k && alive[j] {
                            counts[j] -= 1;
                        } else if j == k && alive[i] {
                            counts[i] -= 1;
                        }
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let kept = alive.iter().filter(|a| **a).count();
        let contacts = touching
            .iter()
            .filter(|(i, j)| alive[*i] && alive[*j])
            .count();
        if kept == 0 {
            0.0
        } else {
            2.0 * contacts as f64 / kept as f64
        }
    }

    /// The contact sums of the last force evaluation.
    pub fn contact_sums(&self) -> ContactSums {
        if !self.stress_pending {
            return self.contacts;
        }
        let counts: usize = self.contact_counts.iter().map(|&c| c as usize).sum();
        ContactSums {
            stress: self.contact_stress(),
            contacts: counts / 2,
            ..self.contacts
        }
    }

    /// `sum l (x) f` over the contacts of the last force evaluation ([`ContactSums::stress`]):
    /// `sum x_i (x) F_i` over the grains, each where the pair loop had it (its position moved by
    /// its wraps since the build, the same bits as its packing), by fixed chunks in order, less
    /// the pairs' image terms.
    pub(super) fn contact_stress(&self) -> Tensor {
        if !self.stress_pending {
            return self.contacts.stress;
        }
        let (position, force) = (&self.grains.position, &self.force);
        let (crossings, cell) = (self.neighbors.crossings(), &self.cell);
        let virial = chunked_sum(position.len(), |i| {
            let crossed = crossings[i];
            let x = if crossed == NO_CROSSING {
                position[i]
            } else {
                position[i] + cell.translation(crossed).0
            };
            stress_contribution(&x, &force[i])
        });
        virial - self.image_stress
    }

    /// The contact sums of the last force evaluation formed whole: before what changes the
    /// grains' positions, order or wraps, or the cell, that they are formed from.
    pub(super) fn form_contact_sums(&mut self) {
        self.contacts = self.contact_sums();
        self.stress_pending = false;
    }

    /// Power the boundaries put in now: with Lees-Edwards images
    /// `-gammadot (sum l_y f_x + sum m v'_y v'_x)`; between walls `-sum_w F_w . v_w` over the
    /// wall grains.
    pub(super) fn boundary_power_now(&self) -> f64 {
        match &self.boundary {
            Boundary::Walls(walls) => -(walls.free..self.grains.len())
                .map(|w| self.force[w].dot(&walls.velocity(w)))
                .sum::<f64>(),
            Boundary::LeesEdwards => {
                let g = &self.grains;
                let kinetic = chunked_sum(self.free(), |i| {
                    let v = g.velocity[i] - self.cell.streaming_velocity(g.position[i].y);
                    g.mass[i] * v.y * v.x
                });
                -self.cell.shear_rate * (self.contact_stress()[(1, 0)] + kinetic)
            }
        }
    }

    /// The ledger's residual as a fraction of what was dissipated (or of the stored energy).
    pub fn residual_fraction(&self) -> f64 {
        // The ledger books each force's power for the half kicks it has acted in, so at the end
        // of a step it is consistent with the velocities as they stand.
        let residual = self.ledger.residual();
        let scale = self.ledger.dissipated();
        residual
            / if scale > 0.0 {
                scale
            } else {
                self.ledger.stored().max(f64::MIN_POSITIVE)
            }
    }
}
