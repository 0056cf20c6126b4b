//! DEM profiles written as a dataset (`dataset.toml` + `profiles.csv`), the format that
//! `segflow fit` reads, so a DEM run or an imported dump is directly a dataset.
//!
//! Pipeline ([`dataset_from_snapshots`]):
//!
//! 1. **Base** `y = 0`: the mean top `z_i + r_i` of the wall particles that lie below the
//!    flowing particles (centre below the lowest 5 % of flowing centres, so a lid or side
//!    wall is not taken); without wall particles the lower box bound (a flat wall). Override
//!    with [`DatasetOptions::base`].
//! 2. **Height** `H` of the flowing layer: from the solid fraction of the flowing particles,
//!    exact-binned in slices of half a small diameter from the base to the box top and averaged
//!    over all snapshots: the bulk value `phi_b` is the median of the slices holding more than
//!    half the maximum; `H` is the highest height where the profile falls to `phi_b / 2`
//!    (linear interpolation between slice centres), i.e. the free surface. Override with
//!    [`DatasetOptions::height`].
//! 3. **Windows**: snapshots in time order are grouped into windows of duration
//!    [`DatasetOptions::window`] (a new window starts at the first snapshot more than the
//!    window after the current window's first snapshot); without a window every snapshot is
//!    its own profile time.
//! 4. **Profiles**: `bins` equal bins tiling `[base, base + H]`, coarse-grained with
//!    [`dem::fields::profile`] and averaged per window ([`dem::fields::average_blocks`]).
//!    Errors ([`DatasetOptions::errors`]): **time-correlated** (the default when the series
//!    has at least [`MIN_ERROR_SAMPLES`] flow snapshots; the error model of the chute recorder,
//!    `chute::record::apply_error_model`): per bin the series of per-snapshot `c` is detrended
//!    by a local linear fit over +- [`DETREND_WINDOWS`] windows, the integrated
//!    autocorrelation time `tau` is pooled over the bins (Sokal's window), and a window mean
//!    of `m` snapshots has `c_err = sigma sqrt(min(1, 2 tau / m))`, `sigma` the r.m.s. of the
//!    detrended series over the same span around the window. Otherwise **blocks**: time
//!    blocks (contiguous groups of snapshots, [`DatasetOptions::blocks`], default every
//!    snapshot its own block up to 10) when a window holds at least 2 snapshots; spatial
//!    blocks ([`DatasetOptions::strips`] equal strips along the flow axis,
//!    [`dem::fields::profile_strips`]) for single snapshots. Block errors treat the snapshots
//!    of a window as independent, which they are not when snapshots are closer than the
//!    correlation time.
//!    With [`DatasetOptions::initial_snapshot`] the first snapshot alone is the initial
//!    profile (the model's initial condition; spatial-block errors) and the windows tile the
//!    rest; its flow columns are those of the first window (the bed is at rest at `t = 0`).
//! 5. **Boundary layers** (column `boundary`): in every snapshot the free surface is found
//!    ([`frame_surface`]: the flowing solid fraction in slices of a quarter small diameter
//!    falls to half its bulk value); a bin is in a boundary layer of that frame when at least
//!    half of it lies within `d_large` of the base or of that surface (a large sphere cannot be
//!    centred closer than `d_large / 2`; its volume reaches `d_large`; [`in_boundary_layer`]).
//!    The column is the fraction of the window's frames in which the bin was; the fit leaves
//!    bins with a time-mean fraction `>= 1/2` out by default. The same definitions as the
//!    chute recorder's.
//! 6. **Rows**: `t` = mean time of the window, `y` = bin centre - base, `c`, `c_err` = block
//!    standard error floored at [`DatasetOptions::c_err_floor`] (pure bins have a zero block
//!    error, and the format needs `c_err > 0`), `gamma_dot = |d vx / dy|` (the model uses the
//!    magnitude), and where every row has a valid value: `vx`, `phi` (all solids: flowing
//!    plus wall particles), `T` (total granular temperature `(T_xx + T_yy + T_zz) / 3`).
//! 7. **Mixture**: `d_small` / `d_large` = twice the mean radius of the flowing small / other
//!    particles, `c_mean` = small volume among all flowing volume (first snapshot).
//! 8. **Direct measurements** ([`direct`], the definitions the chute recorder shares):
//!    columns `w_s` (the small spheres' velocity along the profile axis relative to the
//!    mixture, window mean, errors by the model of `c`) and `D_msd` (mean-square
//!    displacements of the particles tracked by id over [`DatasetOptions::msd_lag`], binned
//!    by their mean height over the lag); where the series cannot give one, it is left out
//!    and [`Conversion::direct`] says why ([`DatasetOptions::require_direct`]: an error).

use dem::fields::{
    AveragedProfile, Axis, FieldsError, Kernel, Profile, ProfileSpec, Snapshot, average_blocks,
    block_ranges, default_blocks, profile, profile_strips,
};
use fitting::data::{Dataset, Row};

pub mod direct;
mod errors;
mod layer;
pub mod stress;
pub use direct::DirectColumns;
use errors::{correlated_errors, median_interval};
use layer::small_radius;
pub use layer::{LayerGeometry, frame_surface, in_boundary_layer, layer_geometry, windows};

/// Half-span of the detrending of the time-correlated errors, in windows (the chute
/// recorder's calibrated value, `chute::record::DETREND_WINDOWS`).
pub const DETREND_WINDOWS: usize = crate::chute::rows::DETREND_WINDOWS;

/// Fewest flow snapshots for which the time-correlated errors are estimated.
pub const MIN_ERROR_SAMPLES: usize = crate::chute::rows::MIN_ERROR_SAMPLES;

/// How `c_err` is estimated (module docs, step 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ErrorMethod {
    /// Time-correlated when the series has at least [`MIN_ERROR_SAMPLES`] flow snapshots,
    /// else blocks.
    #[default]
    Auto,
    /// Time-correlated (detrended series, pooled integrated autocorrelation time); an error
    /// when the series is too short.
    Correlated,
    /// Time blocks within a window, spatial strips for single snapshots.
    Blocks,
}

/// The time-correlated error model as estimated.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CorrelatedErrors {
    /// Pooled integrated autocorrelation time of the detrended bin fractions [snapshots].
    pub tau_samples: f64,
    /// The same in seconds (times the median snapshot interval).
    pub tau_s: f64,
    /// Sokal window used [snapshots].
    pub window: usize,
    /// Half-span of the local linear detrending [snapshots].
    pub detrend_half_span: usize,
    /// Flow snapshots in the series.
    pub samples: usize,
}

/// Options of the conversion (defaults in [`Default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetOptions {
    /// Dataset name.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Profile axis (normal to the base), default z.
    pub axis: Axis,
    /// Streamwise axis, default x.
    pub flow_axis: Axis,
    /// Number of equal bins tiling `[0, H]`, default 20 (used when `bin_width` is `None`).
    pub bins: usize,
    /// Bin width in large diameters: the number of bins is then the nearest whole number of
    /// such bins in the layer depth (at least 2), as the chute pipeline's `output.bin_width`
    /// gives it; `None` (default): `bins`.
    pub bin_width: Option<f64>,
    /// Coarse-graining kernel, default exact binning.
    pub kernel: Kernel,
    /// Species (type - 1 for dumps) counted as small, default `[0]`.
    pub small_species: Vec<u32>,
    /// Window duration [s]; `None` (default): every snapshot is its own window.
    pub window: Option<f64>,
    /// Time blocks per window; `None` (default): [`default_blocks`].
    pub blocks: Option<usize>,
    /// Strips along the flow axis for spatial blocks in single-snapshot windows, default 4.
    pub strips: usize,
    /// Lower bound of `c_err`, default 0.005.
    pub c_err_floor: f64,
    /// Base height (box coordinate) [m]; `None` (default): from the wall particles.
    pub base: Option<f64>,
    /// Flowing-layer depth [m]; `None` (default): from the solid-fraction profile.
    pub height: Option<f64>,
    /// Subtracted from every time [s] so that t = 0 is the start of the flow, default 0.
    pub time_offset: f64,
    /// How `c_err` is estimated, default [`ErrorMethod::Auto`].
    pub errors: ErrorMethod,
    /// The first snapshot alone is the initial profile (default false).
    pub initial_snapshot: bool,
    /// Lag of the mean-square displacements of `D_msd` [s]; `None` (default): the span of a
    /// window (first to last snapshot, the median over the windows), as the chute recorder
    /// takes the displacement over a window.
    pub msd_lag: Option<f64>,
    /// Whether `w_s` and `D_msd` must be measured (an error naming why not); default false:
    /// columns that cannot be measured are left out and [`Conversion::direct`] says why.
    pub require_direct: bool,
}

impl Default for DatasetOptions {
    fn default() -> Self {
        DatasetOptions {
            name: "dem".into(),
            description: "Depth profiles coarse-grained from DEM snapshots".into(),
            axis: Axis::Z,
            flow_axis: Axis::X,
            bins: 20,
            bin_width: None,
            kernel: Kernel::Exact,
            small_species: vec![0],
            window: None,
            blocks: None,
            strips: 4,
            c_err_floor: 0.005,
            base: None,
            height: None,
            time_offset: 0.0,
            errors: ErrorMethod::Auto,
            initial_snapshot: false,
            msd_lag: None,
            require_direct: false,
        }
    }
}

/// Errors of the conversion.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// An option is out of range.
    #[error("{field} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// The option.
        field: &'static str,
        /// Its value.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The snapshots do not allow the conversion.
    #[error("{0}")]
    Data(String),
    /// Coarse-graining failed.
    #[error("coarse-graining: {0}")]
    Fields(#[from] FieldsError),
    /// The dataset could not be built or written.
    #[error(transparent)]
    Dataset(#[from] fitting::data::DataError),
}

fn bad(field: &'static str, value: impl std::fmt::Display, allowed: &'static str) -> DatasetError {
    DatasetError::OutOfRange {
        field,
        value: value.to_string(),
        allowed,
    }
}

/// What came out of a conversion, besides the dataset.
#[derive(Debug, Clone)]
pub struct Conversion {
    /// The dataset (checked: it loads again once written).
    pub dataset: Dataset,
    /// The flowing layer used.
    pub geometry: LayerGeometry,
    /// The number of bins used (given, or from [`DatasetOptions::bin_width`]).
    pub bins: usize,
    /// The averaged profiles, one per window.
    pub profiles: Vec<AveragedProfile>,
    /// Optional columns left out because some row had no valid value (`T`, `vx`, `phi`).
    pub dropped_columns: Vec<&'static str>,
    /// Rows whose `c_err` was raised to the floor.
    pub floored: usize,
    /// Whether the errors are spatial (strip) block errors.
    pub spatial_blocks: bool,
    /// The time-correlated error model, where it was used.
    pub correlated: Option<CorrelatedErrors>,
    /// Bins (of the fitted profiles) flagged as boundary layers: time-mean `boundary >= 1/2`.
    pub boundary_bins: Vec<usize>,
    /// Intensity of segregation of the small species on the dataset's bins, per snapshot:
    /// `(t, IS)` (t after the offset).
    pub index_series: Vec<(f64, f64)>,
    /// Onset of segregation of that series (`t_95` of the saturating exponential,
    /// `chute::onset`, the definition the chute pipeline uses); `None` where it cannot be
    /// fitted (fewer than 4 snapshots).
    pub dem_onset: Option<crate::chute::onset::Onset>,
    /// The direct measurements `w_s` and `D_msd` per window ([`direct`]), and why a column
    /// is absent.
    pub direct: DirectColumns,
}

fn validate(opts: &DatasetOptions, snaps: &[Snapshot]) -> Result<(), DatasetError> {
    if snaps.is_empty() {
        return Err(DatasetError::Data("no snapshot to convert".into()));
    }
    if opts.bins == 0 {
        return Err(bad("bins", 0, ">= 1"));
    }
    if let Some(w) = opts.bin_width
        && !(w > 0.0 && w.is_finite())
    {
        return Err(bad("bin width", w, "finite, > 0 large diameters"));
    }
    if opts.axis == opts.flow_axis {
        return Err(bad(
            "flow axis",
            opts.flow_axis,
            "an axis other than the profile axis",
        ));
    }
    if !(opts.c_err_floor > 0.0 && opts.c_err_floor.is_finite()) {
        return Err(bad("c_err floor", opts.c_err_floor, "finite, > 0"));
    }
    if let Some(w) = opts.window
        && !(w > 0.0 && w.is_finite())
    {
        return Err(bad("window", w, "finite, > 0 s"));
    }
    if let Some(l) = opts.msd_lag
        && !(l > 0.0 && l.is_finite())
    {
        return Err(bad("msd lag", l, "finite, > 0 s"));
    }
    if opts.blocks == Some(0) {
        return Err(bad("blocks", 0, ">= 1"));
    }
    if opts.strips < 2 {
        return Err(bad("strips", opts.strips, ">= 2"));
    }
    if opts.small_species.is_empty() {
        return Err(bad("small species", "none", "at least one species"));
    }
    for w in snaps.windows(2) {
        if w[1].time < w[0].time {
            return Err(DatasetError::Data(format!(
                "snapshots are not in time order (t = {} after t = {})",
                w[1].time, w[0].time
            )));
        }
    }
    Ok(())
}

/// Converts snapshots (time order) into a checked dataset (see the module docs).
pub fn dataset_from_snapshots(
    snaps: &[Snapshot],
    opts: &DatasetOptions,
) -> Result<Conversion, DatasetError> {
    let geometry = layer_geometry(snaps, opts)?;
    // Mixture from the first snapshot.
    let s0 = &snaps[0];
    let (mut v_small, mut v_all, mut r_large, mut n_large) = (0.0, 0.0, 0.0, 0usize);
    for i in 0..s0.len() {
        if s0.is_wall[i] {
            continue;
        }
        let v = s0.volume(i);
        v_all += v;
        if opts.small_species.contains(&s0.species[i]) {
            v_small += v;
        } else {
            r_large += s0.radius[i];
            n_large += 1;
        }
    }
    let d_small = 2.0 * small_radius(s0, &opts.small_species)?;
    if n_large == 0 {
        return Err(DatasetError::Data(
            "no flowing particle of a large species: a dataset needs a bidisperse mixture".into(),
        ));
    }
    let d_large = 2.0 * r_large / n_large as f64;
    let c_mean = v_small / v_all;
    // The bins: as given, or the nearest whole number of `bin_width` large diameters.
    let resolved;
    let opts = match opts.bin_width {
        Some(w) => {
            resolved = DatasetOptions {
                bins: ((geometry.height / (w * d_large)).round() as usize).max(2),
                bin_width: None,
                ..opts.clone()
            };
            &resolved
        }
        None => opts,
    };
    let mut spec = ProfileSpec::new(
        opts.axis,
        geometry.base,
        geometry.base + geometry.height,
        opts.bins,
    );
    spec.flow_axis = opts.flow_axis;
    spec.kernel = opts.kernel;
    spec.small_species = opts.small_species.clone();
    spec.walls_in_solid_fraction = true;
    // The flow snapshots (after the initial one, if it stands alone) and their windows.
    let first_flow = usize::from(opts.initial_snapshot);
    if opts.initial_snapshot && snaps.len() < 2 {
        return Err(DatasetError::Data(
            "the initial snapshot stands alone, so at least one more snapshot is needed".into(),
        ));
    }
    let flow = &snaps[first_flow..];
    let times: Vec<f64> = flow.iter().map(|s| s.time).collect();
    let ranges = windows(&times, opts.window);
    let correlated = match opts.errors {
        ErrorMethod::Blocks => false,
        ErrorMethod::Auto => flow.len() >= MIN_ERROR_SAMPLES,
        ErrorMethod::Correlated => {
            if flow.len() < MIN_ERROR_SAMPLES {
                return Err(DatasetError::Data(format!(
                    "the time-correlated error model needs at least {MIN_ERROR_SAMPLES} flow \
                     snapshots, the series has {} (allowed: more snapshots, or the block errors)",
                    flow.len()
                )));
            }
            true
        }
    };
    let mut averaged = Vec::new();
    let mut spatial_blocks = false;
    let mut series: Vec<Vec<f64>> = Vec::new();
    // IS of every snapshot on the dataset's bins (the DEM onset).
    let mut index_series = Vec::with_capacity(snaps.len());
    for sn in snaps {
        let c = profile(sn, &spec)?.concentration();
        if let Ok(is) = dem::fields::measures::intensity_of_segregation(&c, c_mean)
            && is.is_finite()
        {
            index_series.push((sn.time - opts.time_offset, is));
        }
    }
    let dem_onset = {
        let t: Vec<f64> = index_series.iter().map(|p| p.0).collect();
        let y: Vec<f64> = index_series.iter().map(|p| p.1).collect();
        crate::chute::onset::onset_time(&t, &y).ok()
    };
    if opts.initial_snapshot {
        let strips = profile_strips(s0, &spec, opts.flow_axis, opts.strips)?;
        averaged.push(average_blocks(
            &strips.into_iter().map(|p| vec![p]).collect::<Vec<_>>(),
        )?);
    }
    for w in &ranges {
        let group = &flow[w.clone()];
        let ps: Vec<Profile> = if group.len() >= 2 || correlated {
            group
                .iter()
                .map(|s| profile(s, &spec))
                .collect::<Result<_, _>>()?
        } else {
            Vec::new()
        };
        if correlated {
            series.extend(ps.iter().map(|p| p.concentration()));
        }
        let blocks: Vec<Vec<Profile>> = if group.len() >= 2 {
            let k = opts.blocks.unwrap_or_else(|| default_blocks(group.len()));
            if k > group.len() {
                return Err(bad(
                    "blocks",
                    k,
                    "at most the number of snapshots in every window",
                ));
            }
            block_ranges(ps.len(), k)
                .into_iter()
                .map(|r| ps[r].to_vec())
                .collect()
        } else {
            if !correlated {
                spatial_blocks = true;
            }
            let mut strips: Vec<Vec<Profile>> = vec![Vec::new(); opts.strips];
            for s in group {
                for (j, p) in profile_strips(s, &spec, opts.flow_axis, opts.strips)?
                    .into_iter()
                    .enumerate()
                {
                    strips[j].push(p);
                }
            }
            strips
        };
        averaged.push(average_blocks(&blocks)?);
    }
    let interval = median_interval(&times);
    let (corr_err, corr_model) = if correlated {
        let (e, m) = correlated_errors(&series, &ranges, interval);
        (Some(e), Some(m))
    } else {
        (None, None)
    };
    let direct = direct::measure(&direct::DirectInput {
        flow,
        ranges: &ranges,
        spec: &spec,
        base: geometry.base,
        height: geometry.height,
        correlated,
        interval,
        blocks: opts.blocks,
        msd_lag: opts.msd_lag,
    })?;
    if opts.require_direct && !(direct.w_s_complete() && direct.msd_complete()) {
        return Err(DatasetError::Data(format!(
            "the direct measurements were asked for but cannot be made: {}",
            direct.notes.join("; ")
        )));
    }
    // Boundary-layer fraction per window and bin, from every frame's free surface.
    let mut boundary: Vec<Vec<f64>> = Vec::with_capacity(averaged.len());
    for w in &ranges {
        let surfaces: Vec<f64> = flow[w.clone()]
            .iter()
            .map(|s| frame_surface(s, opts, &geometry, d_small, d_large))
            .collect::<Result<_, _>>()?;
        boundary.push(
            (0..opts.bins)
                .map(|b| {
                    surfaces
                        .iter()
                        .filter(|&&s| in_boundary_layer(b, opts.bins, geometry.height, d_large, s))
                        .count() as f64
                        / surfaces.len() as f64
                })
                .collect(),
        );
    }
    if opts.initial_snapshot {
        let first = boundary[0].clone();
        boundary.insert(0, first);
    }
    // Rows.
    let mut rows = Vec::new();
    let mut floored = 0;
    let fk = opts.flow_axis.index();
    let mut has_t = true;
    let mut has_vx = true;
    let mut has_phi = true;
    for (wi, a) in averaged.iter().enumerate() {
        // The initial profile takes the flow columns of the first window.
        let flow_of = if opts.initial_snapshot && wi == 0 {
            &averaged[1]
        } else {
            a
        };
        let flow_index = wi.checked_sub(first_flow);
        for b in 0..a.centres.len() {
            let c = a.concentration[b];
            let y = a.centres[b] - geometry.base;
            if !c.mean.is_finite() {
                return Err(DatasetError::Data(format!(
                    "no flowing particle in the bin at y = {y:.6} m at t = {} s: use fewer bins \
                     or give the height",
                    a.time
                )));
            }
            let mut c_err = match (&corr_err, flow_index) {
                (Some(e), Some(w)) => e[w][b],
                _ => c.err,
            };
            if c_err.is_nan() || c_err < opts.c_err_floor {
                c_err = opts.c_err_floor;
                floored += 1;
            }
            let g = flow_of.shear_rate[b].mean.abs();
            if !g.is_finite() {
                return Err(DatasetError::Data(format!(
                    "no shear rate in the bin at y = {y:.6} m at t = {} s",
                    flow_of.time
                )));
            }
            let t = flow_of.temperature_total[b].mean;
            let vx = flow_of.velocity[b][fk].mean;
            let phi = a.solid_fraction[b].mean;
            has_t &= t.is_finite() && t > 0.0;
            has_vx &= vx.is_finite();
            has_phi &= phi > 0.0 && phi <= 1.0;
            let mut extra = std::collections::BTreeMap::new();
            extra.insert("boundary".to_string(), boundary[wi][b]);
            // The initial profile takes the first window's direct measurements.
            let dw = flow_index.unwrap_or(0);
            if let Some(ws) = direct.w_s.as_ref().filter(|_| direct.w_s_complete()) {
                extra.insert("w_s".to_string(), ws[dw][b]);
            }
            if let Some(e) = direct
                .w_s_err
                .as_ref()
                .filter(|_| direct.w_s_err_complete())
            {
                extra.insert("w_s_err".to_string(), e[dw][b]);
            }
            if let Some(m) = direct.msd.as_ref().filter(|_| direct.msd_complete()) {
                extra.insert("D_msd".to_string(), m[dw].d[b]);
                if direct.msd_err_complete() {
                    extra.insert("D_msd_err".to_string(), m[dw].err[b]);
                }
            }
            rows.push(Row {
                t: a.time - opts.time_offset,
                y,
                c: c.mean,
                c_err,
                gamma_dot: g,
                temperature: Some(t),
                vx: Some(vx),
                phi: Some(phi),
                extra,
            });
        }
    }
    let mut dropped_columns = Vec::new();
    for (keep, name) in [(has_t, "T"), (has_vx, "vx"), (has_phi, "phi")] {
        if !keep {
            dropped_columns.push(name);
        }
    }
    for r in &mut rows {
        if !has_t {
            r.temperature = None;
        }
        if !has_vx {
            r.vx = None;
        }
        if !has_phi {
            r.phi = None;
        }
    }
    if let Some(r) = rows.iter().find(|r| r.t < 0.0) {
        return Err(DatasetError::Data(format!(
            "time {} s is negative after subtracting the offset {} s",
            r.t, opts.time_offset
        )));
    }
    let mut provenance = toml::Table::new();
    provenance.insert("code".into(), "segflow coarse-grain".into());
    provenance.insert("kernel".into(), format!("{:?}", opts.kernel).into());
    provenance.insert("base".into(), geometry.base.into());
    provenance.insert("phi_bulk".into(), geometry.phi_bulk.into());
    provenance.insert("snapshots".into(), (snaps.len() as i64).into());
    provenance.insert(
        "errors".into(),
        match &corr_model {
            Some(m) => format!(
                "time-correlated: tau_int = {:.3} snapshots ({:.4} s), detrended over +-{} \
                 snapshots, {} flow snapshots",
                m.tau_samples, m.tau_s, m.detrend_half_span, m.samples
            ),
            None if spatial_blocks => format!(
                "spatial blocks: {} strips along {}",
                opts.strips, opts.flow_axis
            ),
            None => "time blocks".to_string(),
        }
        .into(),
    );
    provenance.insert(
        "boundary".into(),
        "fraction of frames with the bin within d_large of the base or of that frame's free \
         surface"
            .into(),
    );
    if direct.w_s_complete() {
        provenance.insert(
            "w_s".into(),
            "velocity along the profile axis of the small spheres minus that of all flowing \
             spheres, sign flipped (positive: sinking), window mean of every snapshot; its standard \
             error (w_s_err, the error model of c) beside it and in direct.csv"
                .into(),
        );
    }
    if let (true, Some(k)) = (direct.msd_complete(), direct.lag_snapshots) {
        provenance.insert("msd_lag_s".into(), (k as f64 * interval).into());
        provenance.insert(
            "D_msd".into(),
            format!(
                "(<dz^2> - <dz>^2) / (2 tau) of the flowing particles tracked by id over lags of \
                 {k} snapshots, binned by their mean height over the lag, lags assigned to the \
                 window of their mid-time; its standard error (D_msd_err, particles as \
                 clusters) beside it and in direct.csv"
            )
            .into(),
        );
    }
    if let Some(o) = &dem_onset {
        provenance.insert("onset_t95".into(), o.t95.into());
        provenance.insert("onset_t95_err".into(), o.t95_err.into());
        provenance.insert("onset_within_record".into(), o.within_record.into());
        provenance.insert(
            "onset".into(),
            "t_95 of IS(t) of the small species on these bins, every snapshot (chute::onset)"
                .into(),
        );
    }
    if opts.initial_snapshot {
        provenance.insert(
            "initial".into(),
            "the first snapshot alone (spatial-block errors; flow columns of the first window)"
                .into(),
        );
    }
    let dataset = Dataset {
        name: opts.name.clone(),
        description: opts.description.clone(),
        d_small,
        d_large,
        c_mean,
        height: geometry.height,
        rows,
        provenance: Some(provenance),
    };
    let prof = dataset.profiles()?;
    let boundary_bins = prof.boundary_bins();
    Ok(Conversion {
        dataset,
        geometry,
        bins: opts.bins,
        profiles: averaged,
        dropped_columns,
        floored,
        spatial_blocks,
        correlated: corr_model,
        boundary_bins,
        index_series,
        dem_onset,
        direct,
    })
}
