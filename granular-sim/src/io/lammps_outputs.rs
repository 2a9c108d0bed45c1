//! The outputs of an exported experiment run on LAMMPS ([`crate::io::lammps`]), read back into
//! the blocks and summaries of granular's own shear runs: each block's means and ledger
//! differences through [`BlockRow::new`], the summary through [`summary_from_blocks`].
//!
//! Every file is checked as it is read: a missing file, a line that is not finite numbers (a
//! run that blew up writes `nan`), a row of
//! the wrong width or at the wrong step, and fewer rows than the manifest's blocks (a run
//! stopped before its end) are refused naming the file and the line.

use crate::SimError;
use crate::io::lammps::{FORMAT, MANIFEST, Manifest, Point};
use crate::measure::summary::{BlockMeans, BlockRow, ShearSummary, summary_from_blocks};
use std::path::Path;

/// One point of the run, measured.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysedPoint {
    /// What the manifest says of it.
    pub point: Point,
    /// Its blocks.
    pub blocks: Vec<BlockRow>,
    /// Their summary.
    pub summary: ShearSummary,
}

/// The manifest of `dir` and each of its points measured.
pub fn analyze(dir: &Path) -> Result<(Manifest, Vec<AnalysedPoint>), SimError> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| SimError::input(&path, e))?;
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| {
        SimError::input(
            &path,
            format!("not the manifest granular export-lammps writes: {e}"),
        )
    })?;
    if manifest.format != FORMAT {
        return Err(SimError::input(
            &path,
            format!("format {} (this granular reads {FORMAT})", manifest.format),
        ));
    }
    for (k, p) in manifest.points.iter().enumerate() {
        let last = (p.blocks as u64)
            .checked_mul(p.per_block)
            .and_then(|steps| steps.checked_add(p.measure_step));
        if p.blocks == 0 || p.per_block == 0 || p.sample_every == 0 || last.is_none() {
            return Err(SimError::input(
                &path,
                format!(
                    "points[{k}]: blocks = {}, per_block = {}, sample_every = {} from \
                     measure_step = {}: each at least 1, the last step within 2^64",
                    p.blocks, p.per_block, p.sample_every, p.measure_step
                ),
            ));
        }
    }
    let points = manifest
        .points
        .iter()
        .enumerate()
        .map(|(k, point)| analyze_point(dir, &manifest, k, point))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((manifest, points))
}

/// The rows of a `fix ave/time` file: `count` rows of `width` values after the step, the
/// `r`-th at step `first + r * every`.
fn rows(
    path: &Path,
    width: usize,
    first: u64,
    every: u64,
    count: usize,
) -> Result<Vec<Vec<f64>>, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e))?;
    let mut rows = Vec::with_capacity(count);
    for (number, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = |why: String| SimError::input(path, format!("line {}: {why}", number + 1));
        if rows.len() == count {
            return Err(at(format!("a row past the {count} the manifest names")));
        }
        let values = line
            .split_whitespace()
            .map(|v| match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(at(format!("`{v}` is not a finite number"))),
            })
            .collect::<Result<Vec<f64>, _>>()?;
        if values.len() != width + 1 {
            return Err(at(format!(
                "{} values, not the step and {width}",
                values.len()
            )));
        }
        let expected = first + rows.len() as u64 * every;
        if values[0] != expected as f64 {
            return Err(at(format!(
                "step {} where the manifest puts step {expected}",
                values[0]
            )));
        }
        rows.push(values[1..].to_vec());
    }
    if rows.len() < count {
        return Err(SimError::input(
            path,
            format!(
                "{} rows of the {count} the manifest names: the run stopped before its end",
                rows.len()
            ),
        ));
    }
    Ok(rows)
}

/// Point `k`'s blocks and summary.
fn analyze_point(
    dir: &Path,
    m: &Manifest,
    k: usize,
    point: &Point,
) -> Result<AnalysedPoint, SimError> {
    let [blocks_file, samples_file, ends_file] = Point::files(k);
    let (n, pb, start) = (point.blocks, point.per_block, point.measure_step);
    let means = rows(&dir.join(&blocks_file), 7, start + pb, pb, n)?;
    let samples = rows(&dir.join(&samples_file), 3, start + pb, pb, n)?;
    let ends = rows(&dir.join(&ends_file), 12, start, pb, n + 1)?;
    // ends: time, ledger channels 1-9, height, kinetic energy.
    let booked = |x: f64| if m.ledger { x } else { f64::NAN };
    let mut blocks = Vec::with_capacity(n);
    let mut work = 0.0;
    for ((mean, sample), end) in means.iter().zip(&samples).zip(ends.windows(2)) {
        let (before, after) = (&end[0], &end[1]);
        let duration = after[0] - before[0];
        let rate = |channel: usize| booked((after[channel] - before[channel]) / duration);
        work += mean[6] * duration;
        blocks.push(BlockRow::new(&BlockMeans {
            shear_rate: point.shear_rate,
            diameter: m.diameter,
            density: m.density,
            grains: m.grains,
            pressure: mean[0],
            shear_stress: mean[1],
            mean_stress: mean[2],
            contact_pressure: mean[3],
            contact_shear_stress: mean[4],
            kinetic_per_grain: mean[5],
            coordination: sample[0],
            elastic_per_contact: booked(sample[1]),
            solid_fraction: sample[2],
            coordination_nonrattler: f64::NAN,
            velocity_profile_slope: f64::NAN,
            dissipation: rate(7),
            sliding: rate(9),
            stiffness: rate(6),
            pressure_control: 0.0,
            beta: (after[10] / before[10]).ln() / (duration * point.shear_rate),
        }));
    }
    // The balance over the measurement: stored energy (kinetic relative to the flow, elastic)
    // gained plus the net loss, against the shear's work.
    let (first, last) = (&ends[0], &ends[n]);
    let dissipated = last[7] - first[7];
    let stored = (last[11] + last[8]) - (first[11] + first[8]);
    let residual = booked((stored + dissipated - work) / dissipated);
    let strain = (n as u64 * pb) as f64 * point.shear_rate * m.dt;
    let summary = summary_from_blocks(
        &blocks,
        m.grains,
        point.shear_rate,
        strain,
        point.transient_strain,
        start + pb * n as u64,
        f64::NAN,
        residual,
    );
    Ok(AnalysedPoint {
        point: point.clone(),
        blocks,
        summary,
    })
}
