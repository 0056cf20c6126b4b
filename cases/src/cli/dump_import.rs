//! What `segflow coarse-grain` adds for dumps in the shape LIGGGHTS users write them: a
//! radius per atom type (`--radius-of-type`), dumps without some position axes, and the
//! per-bin mean forces (`forces.csv`) of dumps with `fx fy fz`.

use crate::fsutil::write_atomic;
use anyhow::Context;
use dem::fields::{ProfileSpec, Snapshot, bin_mean_vectors};
use dem::io::dump::DumpFrame;
use std::fmt::Write as _;
use std::path::Path;

/// Parses one `TYPE=VALUE` pair of a per-atom-type option: the type a whole number from 1,
/// the value finite and > 0 (`what` names it in the messages, `unit` its unit, `example` a
/// valid pair).
pub(crate) fn parse_type_value(
    s: &str,
    what: &str,
    unit: &str,
    example: &str,
) -> Result<(u32, f64), String> {
    let (t, v) = s.split_once('=').ok_or_else(|| {
        format!(
            "`{s}`: expected TYPE={}, e.g. {example}",
            what.to_uppercase()
        )
    })?;
    let t: u32 = t
        .trim()
        .parse()
        .ok()
        .filter(|&t| t >= 1)
        .ok_or_else(|| format!("`{s}`: type `{t}` is not an integer >= 1"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: {what} `{v}` is not a number"))?;
    if !(v > 0.0 && v.is_finite()) {
        return Err(format!(
            "`{s}`: {what} {v} is out of range (allowed: > 0 {unit})"
        ));
    }
    Ok((t, v))
}

/// Parses one `TYPE=RADIUS` pair of `--radius-of-type` (type from 1, radius [m] finite > 0).
pub(crate) fn parse_radius_of_type(s: &str) -> Result<(u32, f64), String> {
    parse_type_value(s, "radius", "m", "1=0.0005")
}

/// Checks that every frame has the position axis `axis` (0 = x, 1 = y, 2 = z), which
/// `needed_for` needs; the error names the file, the line and the missing column.
pub(crate) fn require_axis(
    frames: &[DumpFrame],
    axis: usize,
    needed_for: &str,
) -> anyhow::Result<()> {
    for f in frames {
        f.require_position(axis, needed_for)?;
    }
    Ok(())
}

/// The header of `forces.csv`: unit of each column in its name.
pub const FORCES_CSV_HEADER: &str = "timestep,t_s,y_m,fx_N,fy_N,fz_N,fx_small_N,fy_small_N,\
fz_small_N,fx_large_N,fy_large_N,fz_large_N";

/// Writes `forces.csv` (atomically): for every snapshot and every bin of `spec` (the
/// dataset's bins), the mean force on the flowing particles, on the small ones (species in
/// `small`) and on the others (large), each particle weighted by the share of its volume in
/// the bin; `NaN` where a bin holds none of them. `y_m` is the bin centre above `base`, `t_s`
/// the snapshot time minus `t0`. Wall particles are left out. Returns the number of rows.
pub(crate) fn write_forces_csv(
    path: &Path,
    frames: &[DumpFrame],
    snaps: &[Snapshot],
    spec: &ProfileSpec,
    small: &[u32],
    base: f64,
    t0: f64,
) -> anyhow::Result<usize> {
    let centres = spec.centres();
    let mut s = String::with_capacity(120 * (1 + frames.len() * centres.len()));
    s.push_str(FORCES_CSV_HEADER);
    s.push('\n');
    let mut rows = 0;
    for (f, snap) in frames.iter().zip(snaps) {
        let Some(force) = &f.force else {
            anyhow::bail!(
                "{} (timestep {}, line {}) has no fx fy fz columns while other snapshots have \
                 them: forces are written only for a series where every snapshot has them",
                f.source.display(),
                f.timestep,
                f.line
            );
        };
        let flowing = |i: usize| !snap.is_wall[i];
        let is_small = |i: usize| small.contains(&snap.species[i]);
        let all = bin_mean_vectors(snap, spec, force, flowing)?;
        let sm = bin_mean_vectors(snap, spec, force, |i| flowing(i) && is_small(i))?;
        let lg = bin_mean_vectors(snap, spec, force, |i| flowing(i) && !is_small(i))?;
        for (b, y) in centres.iter().enumerate() {
            let _ = write!(s, "{},{},{}", f.timestep, snap.time - t0, y - base);
            for v in [all[b], sm[b], lg[b]] {
                let _ = write!(s, ",{},{},{}", v[0], v[1], v[2]);
            }
            s.push('\n');
            rows += 1;
        }
    }
    write_atomic(path, s.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    Ok(rows)
}
