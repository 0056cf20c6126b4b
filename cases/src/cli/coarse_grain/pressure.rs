//! The pressure columns of `segflow coarse-grain`: from the dumps' per-atom stress or, with
//! `--overburden`, from the weight of the measured bed, and the species' densities they need.

use super::CoarseGrainArgs;
use crate::cli::UsageError;
use crate::dataset::{DatasetOptions, stress};
use anyhow::Context;
use dem::fields::Snapshot;

/// The pressure columns (`p`, `p_err`, `I`) from the dumps' per-atom stress, added to the
/// conversion's rows ([`stress`]); `None` when the dumps have no stress columns and none were
/// named.
pub(super) fn pressure_columns(
    args: &CoarseGrainArgs,
    frames: &[dem::io::dump::DumpFrame],
    snaps: &[Snapshot],
    opts: &DatasetOptions,
    conv: &mut crate::dataset::Conversion,
) -> anyhow::Result<Option<stress::PressureColumns>> {
    let names: Option<[String; 3]> = if args.stress_columns.len() == 3 {
        Some([
            args.stress_columns[0].clone(),
            args.stress_columns[1].clone(),
            args.stress_columns[2].clone(),
        ])
    } else {
        frames
            .first()
            .and_then(|f| stress::detect_columns(&f.columns))
    };
    if names.is_none()
        && args.overburden.is_none()
        && let Some((f, n)) = frames
            .iter()
            .find_map(|f| stress::detect_columns(&f.columns).map(|n| (f, n)))
    {
        // Not an error: the concentration columns do not need the stress, and a series
        // continued with stress dumps is a common way to add it.
        let first = &frames[0];
        eprintln!(
            "warning: the dump series is mixed: {}:{} (timestep {}) carries the stress columns \
             {}, the first frame {}:{} (timestep {}) does not, so the dataset gets no pressure \
             column; coarse-grain the frames with stress alone for p from the contact stress, \
             or give --overburden ANGLE_DEG (with --density) for p from the weight of the bed",
            f.source.display(),
            f.line,
            f.timestep,
            n.join(" "),
            first.source.display(),
            first.line,
            first.timestep
        );
    }
    if let Some(angle) = args.overburden {
        if let Some(n) = &names {
            return Err(UsageError(format!(
                "--overburden is for dumps without per-atom stress, but these carry the stress \
                 columns {} (the pressure is then taken from them): give one source of p, \
                 drop --overburden or coarse-grain dumps without stress columns",
                n.join(" ")
            ))
            .into());
        }
        if !(angle.is_finite() && (0.0..90.0).contains(&angle)) {
            return Err(UsageError(format!(
                "--overburden {angle} is out of range (allowed: the chute's inclination in \
                 [0, 90) degrees)"
            ))
            .into());
        }
        if !(args.gravity.is_finite() && args.gravity > 0.0) {
            return Err(UsageError(format!(
                "--gravity {} is out of range (allowed: > 0 m/s^2)",
                args.gravity
            ))
            .into());
        }
        let Some(density) = species_density(args, frames)? else {
            return Err(UsageError(
                "--overburden needs the particle densities (--density TYPE=KG_PER_M3 for \
                 every flowing type): the weight of the bed is rho g cos(theta) times its \
                 solid volume"
                    .into(),
            )
            .into());
        };
        return Ok(Some(stress::add_overburden(
            conv,
            snaps,
            opts,
            density,
            angle,
            args.gravity,
        )));
    }
    let names = match names {
        Some(n) => n,
        None if !args.density.is_empty() => {
            return Err(UsageError(
                "--density is for the pressure and the inertial number, which need per-atom \
                 stress columns (`c_NAME[1..3]` of compute stress/atom, or --stress-columns) \
                 or --overburden ANGLE_DEG; the dumps have no stress columns"
                    .into(),
            )
            .into());
        }
        None => return Ok(None),
    };
    let density = species_density(args, frames)?;
    let stress = stress::read_stress(frames, &names).context("reading the stress columns")?;
    Ok(Some(stress::add_pressure(
        conv, snaps, &stress, opts, names, density,
    )))
}

/// The densities of the two species from `--density` (`None` without it): one per
/// species, every flowing type of the first frame given.
fn species_density(
    args: &CoarseGrainArgs,
    frames: &[dem::io::dump::DumpFrame],
) -> anyhow::Result<Option<stress::SpeciesDensity>> {
    if args.density.is_empty() {
        return Ok(None);
    }

    let first = &frames[0];
    let group = |small: bool| -> anyhow::Result<f64> {
        let mut value: Option<(u32, f64)> = None;
        let types: std::collections::BTreeSet<u32> = first
            .atom_type
            .iter()
            .copied()
            .filter(|t| !args.wall_types.contains(t) && args.small_type.contains(t) == small)
            .collect();
        for t in types {
            let Some(&(_, rho)) = args.density.iter().rev().find(|(ty, _)| *ty == t) else {
                return Err(UsageError(format!(
                    "--density gives no density for type {t} (a flowing {} type)",
                    if small { "small" } else { "large" }
                ))
                .into());
            };
            if let Some((t0, r0)) = value
                && r0 != rho
            {
                return Err(UsageError(format!(
                    "--density: types {t0} and {t} of the {} species have different \
                         densities ({r0} and {rho} kg/m^3); the inertial number takes one per \
                         species",
                    if small { "small" } else { "large" }
                ))
                .into());
            }
            value = Some((t, rho));
        }
        Ok(value.map_or(f64::NAN, |v| v.1))
    };
    Ok(Some(stress::SpeciesDensity {
        small: group(true)?,
        large: group(false)?,
    }))
}
