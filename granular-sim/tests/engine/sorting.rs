//! The grains renumbered in spatial order during a run: every grain keeps its state and its
//! identifier, every contact its history, neighbours come close in memory, the run after it is
//! the same physics to rounding, and the renumbering at its interval is the same on one and two
//! threads and after a resume.

use granular_core::Vector;
use granular_sim::presets::Preset;
use granular_sim::simulation::{SORT_FROM_GRAINS, SORT_INTERVAL, Simulation};
use granular_sim::state::cell::ShearCell;
use granular_sim::state::grains::Grains;
use granular_sim::state::packing::{Random, bidisperse, random_loose, tile};
use std::collections::BTreeMap;

/// 2000 DS1 grains at solid fraction 0.3, random velocities of order 1 about a shear flow,
/// numbered at random (the order a long run mixes a packing into), 100 steps of a fiftieth of a
/// collision in: a dense gas with a hundred or more contacts and their springs.
fn mixed_gas() -> Simulation {
    let (mut cell, grains) = random_loose(&bidisperse(2000, 1.0, 1.2), 1.0, 0.3, 11).unwrap();
    cell.shear_rate = 0.5;
    let mut random = Random::new(3);
    let mut grains = grains.permuted(&random.permutation(grains.len()));
    stir(&cell, &mut grains, &mut random);
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let mut sim = Simulation::new(law, cell, grains, 5e-4, 0.2).unwrap();
    for _ in 0..100 {
        sim.step().unwrap();
    }
    sim
}

/// Random velocities about the shear flow of `cell` and random spins, each component uniform
/// in [-1, 1) (drawn in grain order, velocity then spin).
pub(crate) fn stir(cell: &ShearCell, grains: &mut Grains, random: &mut Random) {
    let mut v = || Vector::new(random.uniform(), random.uniform(), random.uniform()) * 2.0;
    for i in 0..grains.len() {
        grains.velocity[i] =
            v() - Vector::repeat(1.0) + cell.streaming_velocity(grains.position[i].y);
        grains.angular_velocity[i] = v() - Vector::repeat(1.0);
    }
}

/// Each grain's state by identifier, and each contact's history by its identifiers' pair
/// (seen from the grain of the smaller identifier).
type ById = (
    BTreeMap<usize, [Vector; 4]>,
    BTreeMap<(usize, usize), granular_core::SpringHistory>,
);

fn by_id(sim: &Simulation) -> ById {
    use granular_core::TangentialModel;
    let g = sim.grains();
    let grains = (0..g.len())
        .map(|i| {
            let state = [
                g.position[i],
                g.velocity[i],
                g.angular_velocity[i],
                sim.force(i),
            ];
            (g.id_of(i), state)
        })
        .collect();
    let mut histories = BTreeMap::new();
    for i in 0..g.len() as u32 {
        for j in i + 1..g.len() as u32 {
            if let Some(h) = sim.history::<granular_core::SpringHistory>(i, j)
                && h != Default::default()
            {
                let (a, b) = (g.id_of(i as usize), g.id_of(j as usize));
                let key = (a.min(b), a.max(b));
                let seen = if a < b {
                    h
                } else {
                    granular_core::HistorySpring::reversed(&h)
                };
                histories.insert(key, seen);
            }
        }
    }
    (grains, histories)
}

/// Mean index distance `j - i` of the neighbour pairs (within contact reach).
fn spread(g: &Grains, sim: &Simulation) -> f64 {
    let list = granular_sim::neighbors::NeighborList::build(sim.cell(), g, 0.2);
    list.pairs
        .iter()
        .map(|&(i, j)| f64::from(j - i))
        .sum::<f64>()
        / list.pairs.len() as f64
}

#[test]
fn a_renumbering_keeps_every_grain_and_contact_and_brings_neighbours_close() {
    let mut sim = mixed_gas();
    let before = by_id(&sim);
    assert!(before.1.len() > 100, "{} springs", before.1.len());
    let spread_before = spread(sim.grains(), &sim);
    let mut twin = sim.clone();
    sim.sort_grains();
    assert_eq!(sim.sorts(), 1);
    let mut ids = sim.grains().id.clone();
    ids.sort_unstable();
    assert!(ids.iter().enumerate().all(|(k, &id)| id as usize == k));
    // Identifiers and indices translate both ways; an identifier of no grain finds none.
    let g = sim.grains();
    assert!((0..g.len()).all(|i| g.index_of(g.id_of(i)) == Some(i)));
    assert_eq!(g.index_of(g.len()), None);
    assert_eq!(twin.grains().index_of(7), Some(7));
    // The same grains and springs to the bit, under new numbers.
    let after = by_id(&sim);
    let grains = before
        .0
        .iter()
        .filter(|(id, s)| after.0.get(id) != Some(s))
        .count();
    let springs = before
        .1
        .iter()
        .filter(|(ids, h)| after.1.get(ids) != Some(h))
        .count();
    assert!(
        grains == 0 && springs == 0 && after.1.len() == before.1.len(),
        "{grains} grains and {springs} of {} springs differ ({} after)",
        before.1.len(),
        after.1.len()
    );
    let spread_after = spread(sim.grains(), &sim);
    println!("mean index distance of neighbours: {spread_before:.0} -> {spread_after:.0}");
    // Random order: about N/3. Sorted in slabs of bins: the spatial-order test's bound.
    assert!(spread_after < 0.25 * spread_before);
    // The records of the last evaluation named the old numbers.
    assert!(sim.contact_records().is_err());
    // The same physics afterwards: only the order of the force sums differs, by rounding
    // (1e-16 relative a step), which 20 steps of a gas, shorter than a collision's 50,
    // do not amplify beyond 1e-12 of a diameter.
    for _ in 0..20 {
        sim.step().unwrap();
        twin.step().unwrap();
    }
    let (a, b) = (by_id(&sim).0, by_id(&twin).0);
    let worst = a
        .iter()
        .map(|(id, s)| (s[0] - b[id][0]).norm())
        .fold(0.0, f64::max);
    println!("largest difference of a position after 20 steps: {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
}

/// The step, run on `threads` threads, `steps` steps, sorting every 25.
fn run_sorting(threads: usize, sim: &mut Simulation, steps: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..steps {
            sim.step().unwrap();
        }
    });
}

#[test]
fn sorting_at_its_interval_is_the_same_on_one_and_two_threads_and_after_a_resume() {
    let mut start = mixed_gas();
    start.set_sort_interval(Some(25));
    let (mut one, mut two) = (start.clone(), start.clone());
    run_sorting(1, &mut one, 150);
    run_sorting(2, &mut two, 150);
    assert!(one.sorts() >= 2, "{} sorts", one.sorts());
    let json = |sim: &Simulation| serde_json::to_string(sim).unwrap();
    assert_eq!(json(&one), json(&two));
    let dir = std::env::temp_dir().join(format!("granular-sorting-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("resume.json");
    let mut first = start.clone();
    run_sorting(2, &mut first, 60);
    first.save(&path).unwrap();
    let mut resumed = Simulation::load(&path).unwrap();
    run_sorting(1, &mut resumed, 90);
    assert_eq!(json(&resumed), json(&one));
    // A checkpoint whose identifiers are not each grain's once is refused, naming them.
    let mut text: serde_json::Value = serde_json::from_str(&json(&one)).unwrap();
    text["grains"]["id"][0] = text["grains"]["id"][1].clone();
    std::fs::write(&path, text.to_string()).unwrap();
    let refused = Simulation::load(&path).err().unwrap().to_string();
    assert!(refused.contains("grains.id[1]"), "{refused}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn only_simulations_that_outgrow_the_caches_sort_by_default() {
    let (cell, grains) = random_loose(&bidisperse(2000, 1.0, 1.2), 1.0, 0.3, 11).unwrap();
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let small = Simulation::new(law, cell, grains.clone(), 2e-3, 0.2).unwrap();
    assert_eq!(small.sort_interval(), 0);
    let (big_cell, big_grains) = tile(&cell, &grains, [3, 3, 1]).unwrap();
    assert!(big_grains.len() >= SORT_FROM_GRAINS);
    let mut big = Simulation::new(law, big_cell, big_grains, 2e-3, 0.2).unwrap();
    assert_eq!(big.sort_interval(), SORT_INTERVAL);
    big.set_sort_interval(Some(0));
    assert_eq!(big.sort_interval(), 0);
}

#[test]
fn dumps_and_exports_write_each_grains_identifier() {
    let mut sim = mixed_gas();
    let dir = std::env::temp_dir().join(format!("granular-sorting-dump-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lines = |sim: &Simulation, name: &str| {
        let path = dir.join(name);
        let mut dump = granular_sim::io::dump::Dump::open(&path, 1, false).unwrap();
        dump.write(sim).unwrap();
        drop(dump);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut atoms: Vec<String> = text
            .lines()
            .skip_while(|l| !l.starts_with("ITEM: ATOMS"))
            .skip(1)
            .map(str::to_owned)
            .collect();
        atoms.sort();
        atoms
    };
    // LAMMPS's data file: its Atoms and Velocities lines, each with its identifier.
    let data = |sim: &Simulation, name: &str| {
        let preset = Preset::named("ds1").unwrap();
        let at = dir.join(name);
        granular_sim::protocol::bench::export_lammps(sim, &preset, 10, &at).unwrap();
        let text = std::fs::read_to_string(at.join("data.lammps")).unwrap();
        let mut atoms: Vec<String> = text
            .lines()
            .skip_while(|l| !l.starts_with("Atoms"))
            .filter(|l| l.split_whitespace().count() >= 6)
            .map(str::to_owned)
            .collect();
        atoms.sort();
        atoms
    };
    let (before, exported) = (lines(&sim, "before.dump"), data(&sim, "before"));
    assert_eq!(before.len(), sim.grains().len());
    assert_eq!(exported.len(), 2 * sim.grains().len());
    sim.sort_grains();
    assert_eq!(lines(&sim, "after.dump"), before);
    assert_eq!(data(&sim, "after"), exported);
    std::fs::remove_dir_all(&dir).ok();
}

/// Between rough walls only the flowing grains are renumbered: the walls' grains keep their
/// places after them (the walls are index ranges), and the run goes on.
#[test]
fn between_walls_the_walls_grains_keep_their_places() {
    let preset = Preset::named("ds1").unwrap();
    let mut sim = granular_sim::protocol::prepare::prepare(&preset, 150, 3, 0.02).unwrap();
    sim.attach_walls(1.2, 2.0, 1.0).unwrap();
    for _ in 0..50 {
        sim.step().unwrap();
    }
    let walls = sim.walls().unwrap();
    let before = sim.grains().clone();
    sim.sort_grains();
    let after = sim.grains();
    let wall_grains = walls.free..before.len();
    assert_eq!(
        after.position[wall_grains.clone()],
        before.position[wall_grains.clone()]
    );
    assert!(
        wall_grains
            .clone()
            .all(|i| after.id_of(i) == before.id_of(i))
    );
    let mut free: Vec<usize> = (0..walls.free).map(|i| after.id_of(i)).collect();
    free.sort_unstable();
    assert!(
        free.iter()
            .enumerate()
            .all(|(k, &id)| id == before.id_of(k))
    );
    for _ in 0..50 {
        sim.step().unwrap();
    }
    assert_eq!(sim.walls().unwrap().free, walls.free);
}
