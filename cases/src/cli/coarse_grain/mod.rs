//! `segflow coarse-grain DUMP... --out DIR`: LAMMPS/LIGGGHTS `dump custom` files to a dataset
//! of depth profiles (`dataset.toml` + `profiles.csv`) that `segflow fit` reads.
//!
//! The method (base, flowing-layer height, windows, block errors) is described in
//! [`crate::dataset`]; the coarse-graining in [`dem::fields`].

use super::UsageError;
use super::dump_import::{self, require_axis};
use super::output::{print_json, table};
use crate::dataset::{DatasetOptions, ErrorMethod, dataset_from_snapshots, direct};
use crate::fsutil;
use anyhow::Context;
use clap::Args;
use dem::fields::{Axis, Kernel, Snapshot};
use dem::io::dump::{ImportOptions, ReadOptions, read_series_with};
use std::path::PathBuf;

mod pressure;
use pressure::pressure_columns;

/// Parses `TYPE=KG_PER_M3` of `--density`.
fn parse_density(s: &str) -> Result<(u32, f64), String> {
    dump_import::parse_type_value(s, "density", "kg/m^3", "1=2500")
}

/// Arguments of `segflow coarse-grain`.
#[derive(Debug, Args)]
#[command(after_help = "\
Example (the LIGGGHTS sample of this repository):
  segflow coarse-grain tests/data/liggghts_dump/flow_*.dump --axis z --bins 20 \\
      --small-type 1 --wall-types 3 --timestep-size 1.3e-5 --out my-dataset

Bins: by default the layer depth is cut into bins of about 0.5 large diameters (the nearest
whole number of them, at least 2); --bin-width W sets W large diameters, --bins N a fixed
count (one or the other).

Times: ITEM: TIME where the dump has it, else timestep x --timestep-size, minus --t0.
y = 0 is the mean top of the wall particles below the flow (the rough base), or the box
bottom without walls; the layer depth is where the flowing solid fraction falls to half its
bulk value (override with --base / --height). Errors (--errors): `correlated` (the default
with at least 10 flow snapshots) detrends each bin's series of c, pools the integrated
autocorrelation time over the bins and gives a window mean of m snapshots
sigma sqrt(min(1, 2 tau / m)), as the chute recorder does; `blocks` treats the snapshots of a
window as independent (--blocks) or uses --strips strips along the flow for single snapshots;
c_err is floored at --c-err-floor where bins are pure. Each frame's free surface is found and
the column `boundary` says in which fraction of a window's frames the bin lay within d_large
of the base or of the surface (fits leave bins with a mean fraction >= 1/2 out by default).
--initial makes the first snapshot alone the initial profile (a run dumped from its mixed
start at t = 0).

Direct measurements (columns `w_s` and `D_msd`, errors in direct.csv): w_s is the small
spheres' velocity along --axis relative to the mixture (positive: sinking), window mean of
every snapshot, errors by the model of c; D_msd = (<dz^2> - <dz>^2) / (2 tau) of the particles
tracked by id over lags of --msd-lag (default: a window's span), binned by their mean height
over the lag. A column that the series cannot give (one snapshot, windows of one snapshot
without --msd-lag, a bin without small spheres) is left out with a note; --direct makes
that an error.

Dumps in other shapes: without x or y (LIGGGHTS' averaging output `id type z vx vy vz`:
depth profiles need only --axis; --vtk, --initial and spatial-block errors need --flow-axis
too), without radius (--radius-of-type 1=0.0005,2=0.001; a radius column wins), gzip files
(by their magic bytes; `flow_*.dump.gz` works as a pattern). With `fx fy fz` columns the
folder also gets forces.csv: per snapshot and bin the mean force [N] on the flowing, the
small and the large particles (each weighted by the share of its volume in the bin).

A time series (the bidisperse chute of docs/peers/liggghts_bidisperse, 201 dumps 0.05 s apart):
  segflow coarse-grain run/dumps_a/flow_*.dump --small-type 1 --wall-types 3 \
      --timestep-size 1.3e-5 --initial --window 0.5 --bins 10 --out chute-a")]
pub struct CoarseGrainArgs {
    /// Dump files (`dump custom` text); a `*` in a file name matches a numbered series.
    /// Snapshots are sorted by timestep.
    #[arg(required = true, value_name = "DUMP")]
    pub dumps: Vec<PathBuf>,
    /// Output folder of the dataset (created if needed).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Profile axis, normal to the base.
    #[arg(long, default_value = "z", value_parser = parse_axis)]
    pub axis: Axis,
    /// Streamwise axis (shear rate d v / d y of this component).
    #[arg(long, default_value = "x", value_parser = parse_axis)]
    pub flow_axis: Axis,
    /// Number of equal bins tiling the flowing layer [0, H] (1..=10000); instead of
    /// --bin-width.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub bins: Option<u32>,
    /// Bin width in large diameters (> 0): the layer depth is cut into the nearest whole
    /// number of such bins (at least 2). Default 0.5 (the chute pipeline's
    /// `output.bin_width`) unless --bins is given.
    #[arg(long, value_name = "D_LARGE", allow_hyphen_values = true)]
    pub bin_width: Option<f64>,
    /// Atom type(s) of the small species (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub small_type: Vec<u32>,
    /// Atom types of wall particles (frozen base, walls), comma-separated; they count in the
    /// solid fraction `phi` only, never in c, velocities or temperature.
    #[arg(long, value_delimiter = ',')]
    pub wall_types: Vec<u32>,
    /// Time-step size dt [s], for t = timestep x dt (needed unless the dump has ITEM: TIME).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub timestep_size: Option<f64>,
    /// Time subtracted from every snapshot time [s] (t = 0 at the start of the flow).
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "SECONDS",
        allow_hyphen_values = true
    )]
    pub t0: f64,
    /// Window duration [s]: snapshots within this time of a window's first snapshot are
    /// averaged into one profile time. Default: every snapshot is its own profile time.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub window: Option<f64>,
    /// Time blocks per window for the standard errors (default: one per snapshot, at most 10).
    #[arg(long)]
    pub blocks: Option<usize>,
    /// Strips along the flow axis for spatial block errors of single-snapshot windows (>= 2).
    #[arg(long, default_value_t = 4)]
    pub strips: usize,
    /// Coarse-graining kernel: `exact` (sphere-slab volumes) or `gaussian` (needs --width).
    #[arg(long, default_value = "exact", value_parser = ["exact", "gaussian"])]
    pub kernel: String,
    /// Gaussian kernel width (standard deviation) [m], cut off at 3 widths.
    #[arg(long, value_name = "METRES", allow_hyphen_values = true)]
    pub width: Option<f64>,
    /// Base height y = 0 in box coordinates [m] (default: top of the wall particles below the flow).
    #[arg(long, value_name = "METRES", allow_hyphen_values = true)]
    pub base: Option<f64>,
    /// Flowing-layer depth H [m] (default: where the solid fraction falls to half its bulk value).
    #[arg(long, value_name = "METRES", allow_hyphen_values = true)]
    pub height: Option<f64>,
    /// Error model of c: `auto` (`correlated` with at least 10 flow snapshots, else
    /// `blocks`), `correlated` (time-correlated, detrended) or `blocks`.
    #[arg(long, default_value = "auto", value_parser = ["auto", "correlated", "blocks"])]
    pub errors: String,
    /// The first snapshot alone is the initial profile (the model's initial condition); the
    /// windows tile the others.
    #[arg(long)]
    pub initial: bool,
    /// Minimum c_err (block errors are zero in pure bins; the format needs c_err > 0).
    #[arg(long, default_value_t = 0.005, allow_hyphen_values = true)]
    pub c_err_floor: f64,
    /// Dataset name (default: the output folder's name).
    #[arg(long)]
    pub name: Option<String>,
    /// Also write the snapshots as VTK files (`particles_NNNNNN.vtp` + `particles.pvd`) here.
    #[arg(long, value_name = "DIR")]
    pub vtk: Option<PathBuf>,
    /// Radius per atom type for dumps without a `radius` (or `diameter`) column,
    /// `TYPE=METRES`, comma-separated or repeated (`--radius-of-type 1=0.0005,2=0.001`); a
    /// radius column in the dump wins.
    #[arg(long, value_name = "TYPE=METRES", value_delimiter = ',', value_parser = dump_import::parse_radius_of_type)]
    pub radius_of_type: Vec<(u32, f64)>,
    /// Lag of the mean-square displacements of `D_msd` [s] (rounded to whole snapshot
    /// intervals). Default: the span of a window (first to last snapshot).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub msd_lag: Option<f64>,
    /// Require the direct measurements `w_s` and `D_msd`: an error saying why when they
    /// cannot be made (by default such columns are left out with a note).
    #[arg(long)]
    pub direct: bool,
    /// The per-atom stress columns (stress times volume, Pa m^3, of `compute stress/atom`)
    /// whose sum is the trace, `XX,YY,ZZ`; default: the first `c_NAME[1..3]` triple of the
    /// dump header, when it has one. They give the pressure `p` (and `p_err`).
    #[arg(long, value_name = "XX,YY,ZZ", value_delimiter = ',', num_args = 1)]
    pub stress_columns: Vec<String>,
    /// Particle density per atom type, `TYPE=KG_PER_M3`, comma-separated or repeated, for the
    /// inertial number `I = gamma_dot d_mix / sqrt(p / rho)` (with the stress columns).
    #[arg(long, value_name = "TYPE=KG_PER_M3", value_delimiter = ',', value_parser = parse_density)]
    pub density: Vec<(u32, f64)>,
    /// For dumps without per-atom stress: write the pressure `p` (with `p_err` and `I`) as
    /// the overburden of the measured bed, the weight normal to the base of the flowing
    /// spheres above each bin centre, `p(y) = rho_s g cos(theta) int_y^H phi dy'` (exact in
    /// a steady periodic chute), with the chute's inclination `ANGLE_DEG` (degrees, in
    /// [0, 90)), `--gravity` and `--density` (needed). Refused when the dumps carry stress
    /// columns (their `p` is the measured one).
    #[arg(long, value_name = "ANGLE_DEG", allow_hyphen_values = true)]
    pub overburden: Option<f64>,
    /// Gravitational acceleration of `--overburden` (m/s^2, > 0).
    #[arg(long, value_name = "M_PER_S2", default_value_t = 9.81)]
    pub gravity: f64,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Default bin width of `segflow coarse-grain` in large diameters (the chute pipeline's
/// `output.bin_width` default).
pub const DEFAULT_BIN_WIDTH: f64 = 0.5;

fn parse_axis(s: &str) -> Result<Axis, String> {
    s.parse()
}

/// Runs `segflow coarse-grain`.
pub fn run(args: CoarseGrainArgs) -> anyhow::Result<()> {
    run_with(args, true).map(drop)
}

/// Runs `segflow coarse-grain` and returns the summary (the `--json` document); prints it
/// (JSON or table) only when `print` is set (library callers such as the Python module).
pub fn run_with(args: CoarseGrainArgs, print: bool) -> anyhow::Result<serde_json::Value> {
    let kernel = match (args.kernel.as_str(), args.width) {
        ("exact", None) => Kernel::Exact,
        ("exact", Some(_)) => {
            return Err(UsageError("--width applies to --kernel gaussian only".into()).into());
        }
        ("gaussian", Some(w)) if w > 0.0 && w.is_finite() => Kernel::Gaussian { width: w },
        ("gaussian", Some(w)) => {
            return Err(UsageError(format!("--width {w} is out of range (allowed: > 0 m)")).into());
        }
        _ => return Err(UsageError("--kernel gaussian needs --width METRES".into()).into()),
    };
    if let Some(dt) = args.timestep_size
        && !(dt > 0.0 && dt.is_finite())
    {
        return Err(UsageError(format!(
            "--timestep-size {dt} is out of range (allowed: > 0 s)"
        ))
        .into());
    }
    if args.strips < 2 {
        return Err(UsageError(format!(
            "--strips {} is out of range (allowed: >= 2)",
            args.strips
        ))
        .into());
    }
    if let Some(l) = args.msd_lag
        && !(l > 0.0 && l.is_finite())
    {
        return Err(UsageError(format!("--msd-lag {l} is out of range (allowed: > 0 s)")).into());
    }
    if !(args.c_err_floor > 0.0 && args.c_err_floor.is_finite()) {
        return Err(UsageError(format!(
            "--c-err-floor {} is out of range (allowed: > 0)",
            args.c_err_floor
        ))
        .into());
    }
    let bin_width = match (args.bins, args.bin_width) {
        (Some(_), Some(_)) => {
            return Err(UsageError(
                "--bins and --bin-width both set the bins: give one of them".into(),
            )
            .into());
        }
        (Some(_), None) => None,
        (None, Some(w)) if w > 0.0 && w.is_finite() => Some(w),
        (None, Some(w)) => {
            return Err(UsageError(format!(
                "--bin-width {w} is out of range (allowed: > 0 large diameters)"
            ))
            .into());
        }
        (None, None) => Some(DEFAULT_BIN_WIDTH),
    };
    if args.axis == args.flow_axis {
        return Err(UsageError("--axis and --flow-axis must differ".into()).into());
    }
    if args.small_type.contains(&0) || args.wall_types.contains(&0) {
        return Err(UsageError("atom types start at 1".into()).into());
    }
    if let Some(t) = args.small_type.iter().find(|t| args.wall_types.contains(t)) {
        return Err(UsageError(format!("type {t} is both --small-type and --wall-types")).into());
    }
    if !args.stress_columns.is_empty() && args.stress_columns.len() != 3 {
        return Err(UsageError(format!(
            "--stress-columns needs three column names (XX,YY,ZZ), got {}: {}",
            args.stress_columns.len(),
            args.stress_columns.join(",")
        ))
        .into());
    }
    let mut read = ReadOptions::default();
    for &(t, r) in &args.radius_of_type {
        if let Some(old) = read.radius_of_type.insert(t, r)
            && old != r
        {
            return Err(UsageError(format!(
                "--radius-of-type gives type {t} two radii ({old} and {r} m)"
            ))
            .into());
        }
    }
    let frames = read_series_with(&args.dumps, &read).context("reading the dump files")?;
    let (k, fk) = (args.axis.index(), args.flow_axis.index());
    require_axis(&frames, k, "the depth profile along --axis")?;
    if args.vtk.is_some() {
        for a in 0..3 {
            require_axis(&frames, a, "VTK output (--vtk)")?;
        }
    }
    if args.initial {
        require_axis(
            &frames,
            fk,
            "the initial profile's spatial-block errors (strips along --flow-axis)",
        )?;
    }
    // Single-snapshot windows with block errors are strips along the flow axis: refused
    // here when asked for, and after the conversion when it chose them.
    const STRIPS_NEED: &str = "spatial-block errors of single-snapshot windows (strips along \
                               --flow-axis; give --window or --errors correlated)";
    let flow_axis_missing = frames.iter().any(|f| !f.has_position[fk]);
    if flow_axis_missing && args.errors == "blocks" && args.window.is_none() {
        require_axis(&frames, fk, STRIPS_NEED)?;
    }
    let import = ImportOptions {
        wall_types: args.wall_types.clone(),
        timestep_size: args.timestep_size,
        time_offset: 0.0,
    };
    let snaps: Vec<Snapshot> = frames
        .iter()
        .map(|f| f.to_snapshot(&import))
        .collect::<Result<_, _>>()
        .context("converting dump snapshots")?;
    check_series(&frames, &args)?;
    if let Some(dir) = &args.vtk {
        let mut series = dem::io::vtk::VtkSeries::new(dir, "particles")?;
        for s in &snaps {
            series.write_step(s)?;
        }
    }
    let name = args.name.clone().unwrap_or_else(|| {
        args.out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "dem".into())
    });
    let opts = DatasetOptions {
        name,
        description: format!(
            "Depth profiles coarse-grained from {} dump snapshot(s) (timesteps {}..{})",
            frames.len(),
            frames.first().map_or(0, |f| f.timestep),
            frames.last().map_or(0, |f| f.timestep)
        ),
        axis: args.axis,
        flow_axis: args.flow_axis,
        bins: args.bins.map_or(20, |b| b as usize),
        bin_width,
        kernel,
        small_species: args.small_type.iter().map(|t| t - 1).collect(),
        window: args.window,
        blocks: args.blocks,
        strips: args.strips,
        c_err_floor: args.c_err_floor,
        base: args.base,
        height: args.height,
        time_offset: args.t0,
        errors: match args.errors.as_str() {
            "correlated" => ErrorMethod::Correlated,
            "blocks" => ErrorMethod::Blocks,
            _ => ErrorMethod::Auto,
        },
        initial_snapshot: args.initial,
        msd_lag: args.msd_lag,
        require_direct: args.direct,
    };
    let mut conv = dataset_from_snapshots(&snaps, &opts).with_context(|| {
        if flow_axis_missing {
            format!(
                "building the dataset (the dumps have no {} column: strips along --flow-axis \
                 are not available)",
                ["x", "y", "z"][fk]
            )
        } else {
            "building the dataset".to_string()
        }
    })?;
    if conv.spatial_blocks {
        require_axis(&frames, fk, STRIPS_NEED)?;
    }
    let pressure = pressure_columns(&args, &frames, &snaps, &opts, &mut conv)?;
    if let Some(p) = pressure.as_ref().filter(|p| p.p)
        && let Some(prov) = conv.dataset.provenance.as_mut()
    {
        // Which measurement the dataset's `p` is: the contact stress or the overburden.
        prov.insert(
            "pressure_source".into(),
            format!("{} ({})", p.source, p.columns.join(" ")).into(),
        );
    }
    conv.dataset
        .write(&args.out)
        .with_context(|| format!("writing the dataset to {}", args.out.display()))?;
    let direct_path = args.out.join("direct.csv");
    let direct_written = match direct::direct_csv(&conv) {
        Some(text) => {
            fsutil::write_atomic(&direct_path, text.as_bytes())
                .with_context(|| format!("writing {}", direct_path.display()))?;
            true
        }
        None => false,
    };
    let forces = if frames.iter().any(|f| f.force.is_some()) {
        let mut spec = crate::dataset::stress::layer_bins(&conv, &opts);
        spec.kernel = kernel;
        let path = args.out.join("forces.csv");
        dump_import::write_forces_csv(
            &path,
            &frames,
            &snaps,
            &spec,
            &opts.small_species,
            conv.geometry.base,
            args.t0,
        )?;
        Some(path)
    } else {
        None
    };
    let ds = &conv.dataset;
    let times: Vec<f64> = conv.profiles.iter().map(|p| p.time - args.t0).collect();
    let summary = serde_json::json!({
        "out": args.out.display().to_string(),
        "snapshots": snaps.len(),
        "profile_times": times,
        "bins": conv.bins,
        "bin_width_d_large": conv.geometry.height / (conv.bins as f64 * ds.d_large),
        "base": conv.geometry.base,
        "height": conv.geometry.height,
        "phi_bulk": conv.geometry.phi_bulk,
        "d_small": ds.d_small,
        "d_large": ds.d_large,
        "c_mean": ds.c_mean,
        "rows": ds.rows.len(),
        "dropped_columns": conv.dropped_columns,
        "c_err_floored_rows": conv.floored,
        "spatial_block_errors": conv.spatial_blocks,
        "correlated_errors": conv.correlated,
        "boundary_bins": conv.boundary_bins,
        "initial_snapshot": args.initial,
        "dem_onset": conv.dem_onset,
        "forces": forces.as_ref().map(|p| p.display().to_string()),
        "pressure": pressure,
        "direct": {
            "w_s": conv.direct.w_s_complete(),
            "D_msd": conv.direct.msd_complete(),
            "msd_lag_s": conv.direct.msd.as_ref().map(|m| m.first().map_or(f64::NAN, |x| x.lag)),
            "file": direct_written.then(|| direct_path.display().to_string()),
            "notes": conv.direct.notes,
        },
    });
    if args.json || !print {
        if print {
            print_json(&summary)?;
        }
        return Ok(summary);
    }
    let rows = vec![
        vec!["quantity".into(), "value".into()],
        vec!["snapshots".into(), snaps.len().to_string()],
        vec![
            "profile times [s]".into(),
            times
                .iter()
                .map(|t| format!("{t:.6}"))
                .collect::<Vec<_>>()
                .join(" "),
        ],
        vec![
            "base (y = 0) [m]".into(),
            format!("{:.6}", conv.geometry.base),
        ],
        vec![
            "layer depth H [m]".into(),
            format!("{:.6}", conv.geometry.height),
        ],
        vec![
            "bins".into(),
            format!(
                "{} of {:.4} m = {:.3} d_large{}",
                conv.bins,
                conv.geometry.height / conv.bins as f64,
                conv.geometry.height / (conv.bins as f64 * ds.d_large),
                if args.bins.is_some() { " (--bins)" } else { "" }
            ),
        ],
        vec![
            "bulk solid fraction".into(),
            format!("{:.4}", conv.geometry.phi_bulk),
        ],
        vec![
            "d_small, d_large [m]".into(),
            format!("{}, {}", ds.d_small, ds.d_large),
        ],
        vec!["c_mean".into(), format!("{:.4}", ds.c_mean)],
        vec!["rows".into(), ds.rows.len().to_string()],
        vec![
            "errors".into(),
            match &conv.correlated {
                Some(m) => format!(
                    "time-correlated: tau_int {:.2} snapshots ({:.3} s), detrended +-{} snapshots",
                    m.tau_samples, m.tau_s, m.detrend_half_span
                ),
                None if conv.spatial_blocks => format!(
                    "spatial blocks ({} strips along {})",
                    args.strips, args.flow_axis
                ),
                None => "time blocks".into(),
            },
        ],
        vec![
            "DEM onset t_95 of IS [s]".into(),
            match &conv.dem_onset {
                Some(o) => format!(
                    "{:.3} +- {:.3}{}",
                    o.t95,
                    o.t95_err,
                    if o.within_record {
                        ""
                    } else {
                        " (beyond the record: extrapolated)"
                    }
                ),
                None => "not fitted (fewer than 4 snapshots)".into(),
            },
        ],
        vec![
            "boundary-layer bins (left out of fits)".into(),
            if conv.boundary_bins.is_empty() {
                "none".into()
            } else {
                conv.boundary_bins
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        ],
        vec![
            "rows with c_err at the floor".into(),
            conv.floored.to_string(),
        ],
        vec![
            "columns left out".into(),
            if conv.dropped_columns.is_empty() {
                "none".into()
            } else {
                conv.dropped_columns.join(", ")
            },
        ],
    ];
    let mut rows = rows;
    rows.push(vec![
        "direct w_s, D_msd".into(),
        match (conv.direct.w_s_complete(), conv.direct.msd_complete()) {
            (true, true) => format!(
                "both (D_msd over lags of {:.4} s), errors in {}",
                conv.direct
                    .msd
                    .as_ref()
                    .and_then(|m| m.first())
                    .map_or(f64::NAN, |x| x.lag),
                direct_path.display()
            ),
            (true, false) => format!("w_s only, errors in {}", direct_path.display()),
            (false, true) => format!("D_msd only, errors in {}", direct_path.display()),
            (false, false) if direct_written => {
                format!("incomplete (see the notes): {}", direct_path.display())
            }
            (false, false) => "none".into(),
        },
    ]);
    for n in &conv.direct.notes {
        rows.push(vec!["note".into(), n.clone()]);
    }
    if let Some(p) = &forces {
        rows.push(vec!["mean forces per bin".into(), p.display().to_string()]);
    }
    rows.push(vec![
        "pressure p, inertial number I".into(),
        match &pressure {
            None => "none (no per-atom stress columns in the dumps, no --overburden)".into(),
            Some(p) => format!(
                "{} from {}: p {}, p_err {}, I {}",
                p.source,
                p.columns.join(" "),
                if p.p { "written" } else { "left out" },
                if p.p_err { "written" } else { "left out" },
                if p.inertial { "written" } else { "left out" },
            ),
        },
    ]);
    for n in pressure.iter().flat_map(|p| &p.notes) {
        rows.push(vec!["note".into(), n.clone()]);
    }
    print!("{}", table(&rows));
    println!("wrote {}", args.out.join("dataset.toml").display());
    Ok(summary)
}

/// Checks that the snapshots are of one system and that the type options name atoms of it:
/// the same number of atoms and the same box across the flow (the solid fraction is per
/// cross-section; the box may grow along the profile axis, as a shrink-wrapped top does),
/// every `--small-type` and `--wall-types` present, and no type whose atoms never move left
/// out of `--wall-types` (a frozen base counted as a species would set d_large and c).
fn check_series(frames: &[dem::io::dump::DumpFrame], args: &CoarseGrainArgs) -> anyhow::Result<()> {
    let Some(first) = frames.first() else {
        return Ok(());
    };
    let at = |f: &dem::io::dump::DumpFrame| {
        format!(
            "{} (timestep {}, line {})",
            f.source.display(),
            f.timestep,
            f.line
        )
    };
    let k = args.axis.index();
    for f in &frames[1..] {
        if f.len() != first.len() {
            anyhow::bail!(
                "{} has {} atoms, {} has {}: snapshots of different systems (atoms inserted or \
                 lost) cannot be averaged into one profile; coarse-grain each set separately",
                at(f),
                f.len(),
                at(first),
                first.len()
            );
        }
        for a in (0..3).filter(|&a| a != k) {
            let (l0, l1) = (first.box_hi[a] - first.box_lo[a], f.box_hi[a] - f.box_lo[a]);
            if (l1 - l0).abs() > 1e-9 * l0.abs().max(l1.abs()) {
                anyhow::bail!(
                    "{} has a box {} m long along {}, {} has {} m: snapshots of different boxes \
                     cannot be averaged (the solid fraction is per cross-section)",
                    at(f),
                    l1,
                    ["x", "y", "z"][a],
                    at(first),
                    l0
                );
            }
        }
    }
    let types: std::collections::BTreeSet<u32> = first.atom_type.iter().copied().collect();
    let listed = types
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    for (option, list) in [
        ("--small-type", &args.small_type),
        ("--wall-types", &args.wall_types),
    ] {
        if let Some(t) = list.iter().find(|t| !types.contains(t)) {
            return Err(UsageError(format!(
                "{option} {t}: no atom of type {t} in {} (types present: {listed})",
                at(first)
            ))
            .into());
        }
    }
    // A type is frozen when none of its atoms ever moves while atoms of another type do.
    let mut moves: std::collections::BTreeMap<u32, bool> =
        types.iter().map(|&t| (t, false)).collect();
    for f in frames {
        for (t, v) in f.atom_type.iter().zip(&f.velocity) {
            if v.iter().any(|&x| x != 0.0) {
                moves.insert(*t, true);
            }
        }
    }
    let frozen: Vec<u32> = moves
        .iter()
        .filter(|(t, m)| !**m && !args.wall_types.contains(t))
        .map(|(t, _)| *t)
        .collect();
    let any_moves = moves.values().any(|&m| m);
    if any_moves && let Some(t) = frozen.first() {
        let n = first.atom_type.iter().filter(|x| *x == t).count();
        let walls: Vec<String> = args
            .wall_types
            .iter()
            .copied()
            .chain(frozen.iter().copied())
            .map(|t| t.to_string())
            .collect();
        return Err(UsageError(format!(
            "type {t}: its {n} atoms have zero velocity in every snapshot (a frozen base or \
             wall?) but --wall-types does not name it, so it would count as a species of the \
             mixture; give --wall-types {}",
            walls.join(",")
        ))
        .into());
    }
    Ok(())
}
