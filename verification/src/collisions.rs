//! Binary collisions as the restitution and closure tests set them up.

use granular_core::{ContactLaw, DampingModel, NormalModel, TangentialModel};
use granular_sim::protocol::collide::{Collision, CollisionReport, Partner, TimeStep, collide};

/// A head-on or oblique impact of two d = 1, density 1 grains at `vn`, `vt` with step
/// `fraction` of the elastic contact time.
pub fn impact(vn: f64, vt: f64, fraction: f64) -> Collision {
    Collision {
        diameter_1: 1.0,
        diameter_2: 1.0,
        density: 1.0,
        density_2: None,
        partner: Partner::Sphere,
        normal_speed: vn,
        tangential_speed: vt,
        time_step: TimeStep::FractionOfContact(fraction),
    }
}

/// Run `collision` with `law`, failing the test with the error's message.
pub fn run<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: ContactLaw<N, D, T>,
    collision: &Collision,
) -> CollisionReport {
    match collide(law, collision) {
        Ok(report) => report,
        Err(error) => panic!("collision {collision:?} failed: {error}"),
    }
}

/// Mass of a d = 1, density 1 sphere.
pub const UNIT_MASS: f64 = std::f64::consts::PI / 6.0;
