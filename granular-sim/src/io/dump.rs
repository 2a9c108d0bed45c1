//! LAMMPS-style text dumps (`dump custom ... id type radius x y z vx vy vz omegax omegay
//! omegaz`), one frame every so many steps, which OVITO and LAMMPS's own tools read. `id` is the
//! grain's identifier plus one, the same grain in every frame however the run renumbers its
//! grains ([`crate::state::grains::Grains::id_of`]). Types: 1
//! flowing grains, 2 bottom-wall grains, 3 top-wall grains. Under Lees-Edwards the box is
//! triclinic (`ITEM: BOX BOUNDS xy xz yz`, tilt `xy` the current image offset), so that a viewer
//! draws the sheared images where they are; between walls it is orthogonal, fixed in y.

use crate::SimError;
use crate::simulation::Simulation;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A dump file being written.
#[derive(Debug)]
pub struct Dump {
    file: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    /// Steps between frames.
    pub every: u64,
}

impl Dump {
    /// Create (or append to, when resuming) `path`, a frame every `every` steps.
    pub fn open(path: &Path, every: u64, append: bool) -> Result<Self, SimError> {
        if every == 0 {
            return Err(SimError::Invalid(
                "--dump 0: a frame every 0 steps is not a frequency; give at least 1".into(),
            ));
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(append)
            .write(true)
            .truncate(!append)
            .open(path)
            .map_err(|e| SimError::output(path, e.to_string()))?;
        Ok(Self {
            file: std::io::BufWriter::new(file),
            path: path.to_path_buf(),
            every,
        })
    }

    /// Write a frame when the step count is a multiple of `every`.
    pub fn maybe_write(&mut self, sim: &Simulation) -> Result<(), SimError> {
        if sim.steps() % self.every == 0 {
            self.write(sim)?;
        }
        Ok(())
    }

    /// Write the current state as one frame.
    pub fn write(&mut self, sim: &Simulation) -> Result<(), SimError> {
        let g = &sim.grains();
        let l = sim.cell().length;
        let mut text = String::with_capacity(120 * g.len() + 300);
        let _ = write!(
            text,
            "ITEM: TIMESTEP\n{}\nITEM: TIME\n{}\nITEM: NUMBER OF ATOMS\n{}\n",
            sim.steps(),
            sim.time(),
            g.len(),
        );
        if sim.walls().is_some() {
            let _ = write!(
                text,
                "ITEM: BOX BOUNDS pp ff pp\n0 {}\n0 {}\n0 {}\n",
                l.x, l.y, l.z
            );
        } else {
            // Lees-Edwards: the image above is displaced by the offset, LAMMPS's tilt xy (taken
            // in [-Lx/2, Lx/2), the same images); the bounds are the box's bounding box.
            let offset = sim.cell().shear_offset;
            let xy = if offset >= 0.5 * l.x {
                offset - l.x
            } else {
                offset
            };
            let _ = write!(
                text,
                "ITEM: BOX BOUNDS xy xz yz pp pp pp\n{} {} {xy}\n0 {} 0\n0 {} 0\n",
                xy.min(0.0),
                l.x + xy.max(0.0),
                l.y,
                l.z
            );
        }
        text.push_str("ITEM: ATOMS id type radius x y z vx vy vz omegax omegay omegaz\n");
        for i in 0..g.len() {
            let kind = match &sim.walls() {
                Some(w) if i >= w.top_start => 3,
                Some(w) if i >= w.free => 2,
                _ => 1,
            };
            let (p, v, w) = (g.position[i], g.velocity[i], g.angular_velocity[i]);
            let _ = writeln!(
                text,
                "{} {kind} {} {} {} {} {} {} {} {} {} {}",
                g.id_of(i) + 1,
                g.radius[i],
                p.x,
                p.y,
                p.z,
                v.x,
                v.y,
                v.z,
                w.x,
                w.y,
                w.z
            );
        }
        self.file
            .write_all(text.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|e| SimError::output(&self.path, e.to_string()))
    }
}
