//! The recorder of a chute realisation: what is kept of every sample (depth profiles of
//! each profile window into dataset rows, the mixing indices and the shear rate, the width
//! study, VTK snapshots), and the files written from it as the run goes.
//!
//! Files of a realisation (in the run folder, or `replica_K/` of it; all written
//! atomically):
//!
//! ```text
//! dataset/dataset.toml   depth profiles c, vx, gamma_dot, phi, T at every profile interval
//! dataset/profiles.csv
//! indices.csv            t_s, IS, RSD, 1 - M_L per sample (dimensionless indices)
//! shear.csv              t_s, depth-averaged shear rate (1/s), mean and surface velocity
//!                        (m/s), fraction of the flowing volume in range, per sample
//! vtk/particles_*.vtp    particle snapshots for ParaView, and vtk/particles.pvd
//! width_study/wW/        the width study's datasets (with `output.width_study`)
//! ```
//!
//! The recorder is checkpointed at the end of a profile window only (the samples of an open
//! window are not part of it, [`Window`]).

use super::binning::{Binning, Direct, RecordError, Sample};
use super::build::Geometry;
use super::case::ChuteCase;
use super::rows::{self, RowRec};
use crate::fsutil::write_atomic;
use dem::fields::Profile;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Bin widths of the width study, in large diameters.
pub const STUDY_WIDTHS: [f64; 3] = [0.25, 0.5, 1.0];

/// The recorder state of one realisation (checkpointed).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RecorderState {
    /// Geometry of the set-up.
    pub geometry: Geometry,
    /// Binning.
    pub binning: Binning,
    /// Dataset rows so far.
    pub rows: Vec<RowRec>,
    /// Time series so far (sample 0: the settled bed at `t = 0`).
    pub samples: Vec<Sample>,
    /// VTK entries `(time, file name)` so far.
    pub vtk: Vec<(f64, String)>,
    /// Profile windows completed.
    pub windows_done: usize,
    /// Wall time spent so far [s].
    pub wall_s: f64,
    /// Time step [s].
    pub dt: f64,
    /// `c` of every bin in every flow sample (for the error model).
    pub series: Vec<Vec<f64>>,
    /// The width study's binnings, rows and series (with `output.width_study`).
    pub study: Vec<StudyState>,
    /// Flowing spheres and their solid volume [m^3] at the start of the flow.
    pub flowing_start: (usize, f64),
    /// The same at the end of the realisation.
    pub flowing_end: (usize, f64),
    /// All particles (flowing and base).
    pub particles: usize,
    /// Steps of the flow phase.
    pub steps: u64,
    /// The open profile window (not checkpointed: checkpoints fall between windows).
    #[serde(skip)]
    pub window: Window,
}

/// One binning of the width study.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyState {
    /// Bin width in large diameters (nominal).
    pub width: f64,
    /// The binning.
    pub binning: Binning,
    /// Dataset rows so far.
    pub rows: Vec<RowRec>,
    /// `c` per bin per flow sample.
    pub series: Vec<Vec<f64>>,
}

/// The samples of the open profile window.
#[derive(Debug, Clone, Default)]
pub struct Window {
    profiles: Vec<Profile>,
    surfaces: Vec<f64>,
    direct: Vec<Direct>,
    study: Vec<Vec<Profile>>,
    t_start: f64,
    start_heights: std::collections::HashMap<u64, f64>,
    started: Option<std::time::Instant>,
    wall0: f64,
}

/// Sizes of the loop derived from the case and the time step. The case guarantees that
/// the duration is a whole number of profile intervals and those of sample intervals
/// ([`super::resolve`]); a sample interval is rounded up to whole steps, so rounding never
/// shortens the run or drops a window.
#[derive(Debug, Clone, Copy)]
pub struct Plan {
    /// Engine steps per sample.
    pub steps_per_sample: u64,
    /// Samples per profile window.
    pub samples_per_window: usize,
    /// Profile windows.
    pub windows: usize,
    /// Samples between VTK files (0: none).
    pub vtk_every: usize,
    /// Windows between checkpoints (0: none).
    pub checkpoint_every: usize,
}

impl Plan {
    /// Samples per profile window (independent of the time step).
    pub fn samples_per_window(case: &ChuteCase) -> usize {
        ((case.profile_interval / case.sample_interval).round() as usize).max(1)
    }

    /// The plan of `case` at time step `dt`.
    pub fn new(case: &ChuteCase, dt: f64) -> Plan {
        let steps_per_sample = ((case.sample_interval / dt - 1e-6).ceil() as u64).max(1);
        let samples_per_window = Plan::samples_per_window(case);
        let windows = ((case.duration / case.profile_interval).round() as usize).max(1);
        let sample_t = steps_per_sample as f64 * dt;
        let window_t = sample_t * samples_per_window as f64;
        let every = |x: f64, unit: f64| {
            if x > 0.0 {
                ((x / unit).round() as usize).max(1)
            } else {
                0
            }
        };
        Plan {
            steps_per_sample,
            samples_per_window,
            windows,
            vtk_every: every(case.vtk_interval, sample_t),
            checkpoint_every: every(case.checkpoint_interval, window_t),
        }
    }
}

/// Flowing spheres and their solid volume [m^3].
pub fn flowing_totals(sys: &dem::System) -> (usize, f64) {
    let p = sys.particles();
    let mut n = 0;
    let mut v = 0.0;
    for k in 0..p.len() {
        if !p.is_wall(k) {
            n += 1;
            v += 4.0 / 3.0 * std::f64::consts::PI * p.radius[k].powi(3);
        }
    }
    (n, v)
}

impl RecorderState {
    /// The recorder of a freshly built realisation: the settled bed as sample 0.
    pub fn new(
        case: &ChuteCase,
        sys: &dem::System,
        geometry: Geometry,
        template: Option<&Binning>,
    ) -> Result<RecorderState, RecordError> {
        let snap = sys.snapshot();
        let mut binning = Binning::from_settled(case, &snap, geometry.z0)?;
        if let Some(t) = template {
            binning = Binning {
                z0: binning.z0,
                ..t.clone()
            };
        }
        let (p0, s0) = binning.sample(&snap)?;
        let study = if case.width_study {
            STUDY_WIDTHS
                .iter()
                .map(|&w| {
                    let bins = ((binning.height / (w * binning.d_large)).round() as usize).max(2);
                    let b = binning.with_bins(bins);
                    let p = b.profile_only(&snap)?;
                    Ok(StudyState {
                        width: w,
                        rows: rows::initial_rows(&b, &p),
                        binning: b,
                        series: Vec::new(),
                    })
                })
                .collect::<Result<Vec<_>, RecordError>>()?
        } else {
            Vec::new()
        };
        Ok(RecorderState {
            geometry,
            rows: rows::initial_rows(&binning, &p0),
            binning,
            samples: vec![s0],
            vtk: Vec::new(),
            windows_done: 0,
            wall_s: 0.0,
            dt: sys.dt(),
            series: Vec::new(),
            study,
            flowing_start: flowing_totals(sys),
            flowing_end: (0, 0.0),
            particles: sys.particles().len(),
            steps: 0,
            window: Window::default(),
        })
    }

    /// Opens a profile window at the engine's present state.
    pub fn open_window(&mut self, sys: &dem::System) {
        let snap = sys.snapshot();
        self.window.t_start = sys.time();
        self.window.start_heights = rows::heights_by_id(&self.binning, &snap);
        self.window.profiles.clear();
        self.window.surfaces.clear();
        self.window.direct.clear();
        self.window.study = vec![Vec::new(); self.study.len()];
        if self.window.started.is_none() {
            self.window.started = Some(std::time::Instant::now());
            self.window.wall0 = self.wall_s;
        }
    }

    /// Whether no window is open (a checkpoint may be taken).
    pub fn between_windows(&self) -> bool {
        self.window.profiles.is_empty()
    }

    /// Writes VTK snapshot number `len(vtk)` of the engine's state into `dir/vtk/`.
    pub fn write_vtk(
        &mut self,
        case: &ChuteCase,
        sys: &dem::System,
        dir: &Path,
    ) -> Result<(), dem::io::vtk::VtkError> {
        dem::io::vtk::write_frame(
            &dir.join("vtk"),
            "particles",
            &mut self.vtk,
            &sys.snapshot(),
            case.vtk_encoding,
        )
        .map(|_| ())
    }

    /// Records one sample of the engine's state; closes the window when it is full.
    pub fn sample(
        &mut self,
        case: &ChuteCase,
        sys: &dem::System,
        dir: &Path,
    ) -> Result<(), super::ChuteError> {
        let plan = Plan::new(case, self.dt);
        let snap = sys.snapshot();
        let (p, s) = self.binning.sample(&snap)?;
        self.series.push(p.concentration());
        for (k, study) in self.study.iter_mut().enumerate() {
            let sp = study.binning.profile_only(&snap)?;
            study.series.push(sp.concentration());
            self.window.study[k].push(sp);
        }
        self.window.direct.push(self.binning.direct(&snap, &p)?);
        self.window.profiles.push(p);
        self.window.surfaces.push(s.surface);
        self.samples.push(s);
        if plan.vtk_every > 0 && (self.samples.len() - 1).is_multiple_of(plan.vtk_every) {
            self.write_vtk(case, sys, dir)?;
        }
        if self.window.profiles.len() < plan.samples_per_window {
            return Ok(());
        }
        let w = &self.window;
        let d_msd = rows::msd_diffusivity(
            &self.binning,
            &w.start_heights,
            &snap,
            sys.time() - w.t_start,
        );
        self.rows.extend(rows::window_rows(
            &self.binning,
            &w.profiles,
            &w.surfaces,
            &w.direct,
            &d_msd,
        )?);
        for (study, ps) in self.study.iter_mut().zip(&w.study) {
            study.rows.extend(rows::window_rows(
                &study.binning,
                ps,
                &w.surfaces,
                &[],
                &[],
            )?);
        }
        self.windows_done += 1;
        if let Some(t0) = w.started {
            self.wall_s = w.wall0 + t0.elapsed().as_secs_f64();
        }
        self.open_window(sys);
        Ok(())
    }
}

/// The dataset of one binning with the error model applied (`None` for the model while too
/// few samples are recorded and the run is not finished).
pub fn build_dataset(
    case: &ChuteCase,
    binning: &Binning,
    rec_rows: &[RowRec],
    series: &[Vec<f64>],
    samples: &[Sample],
    finished: bool,
) -> Result<(fitting::Dataset, Option<rows::ErrorModel>), super::ChuteError> {
    let spw = Plan::samples_per_window(case);
    let mut rows = rec_rows.to_vec();
    rows::fill_initial_flow(&mut rows, binning.bins);
    // Boundary layers from every frame's free surface (sample 0 is the settled bed).
    if samples.len() > 1 && samples[1..].iter().all(|s| s.surface > 0.0) {
        let frames: Vec<f64> = samples[1..].iter().map(|s| s.surface).collect();
        let per: Vec<&[f64]> = frames.chunks(spw.max(1)).collect();
        binning.set_boundary(&mut rows, &per);
    }
    let em = match rows::apply_error_model(binning, &mut rows, series, spw, case.sample_interval) {
        Ok(em) => Some(em),
        Err(e) if finished => return Err(e.into()),
        Err(_) => None,
    };
    let mut ds = rows::dataset(case, binning, &rows);
    if let (Some(em), Some(p)) = (&em, ds.provenance.as_mut()) {
        p.insert(
            "errors".into(),
            format!(
                "time-correlated: tau_int = {:.2} samples ({:.3} s), detrended over +-{} samples, \
                 {} samples per window",
                em.tau_samples, em.tau_s, em.detrend_half_span, em.samples_per_window
            )
            .into(),
        );
        p.insert("tau_int_s".into(), em.tau_s.into());
        p.insert(
            "bin_width_dl".into(),
            (binning.height / binning.bins as f64 / binning.d_large).into(),
        );
    }
    Ok((ds, em))
}

/// Writes the dataset and the time series of a realisation as they stand.
pub fn write_outputs(
    case: &ChuteCase,
    st: &RecorderState,
    out: &Path,
    finished: bool,
) -> Result<(fitting::Dataset, Option<rows::ErrorModel>), super::ChuteError> {
    let (ds, em) = build_dataset(
        case,
        &st.binning,
        &st.rows,
        &st.series,
        &st.samples,
        finished,
    )?;
    if st.windows_done > 0 {
        ds.write(&out.join("dataset"))?;
    }
    if finished && st.windows_done > 0 {
        for study in &st.study {
            let (sd, _) = build_dataset(
                case,
                &study.binning,
                &study.rows,
                &study.series,
                &st.samples,
                true,
            )?;
            sd.write(&out.join("width_study").join(format!("w{}", study.width)))?;
        }
    }
    let write = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        write_atomic(&p, bytes).map_err(|source| super::ChuteError::Write { path: p, source })
    };
    write("indices.csv", rows::indices_csv(&st.samples).as_bytes())?;
    write("shear.csv", rows::shear_csv(&st.samples).as_bytes())?;
    if !st.vtk.is_empty() {
        std::fs::create_dir_all(out.join("vtk")).map_err(|source| super::ChuteError::Write {
            path: out.join("vtk"),
            source,
        })?;
        write(
            "vtk/particles.pvd",
            dem::io::vtk::pvd_string(&st.vtk).as_bytes(),
        )?;
    }
    Ok((ds, em))
}

/// A recorder with every field filled, for the checkpoint's layout fingerprint.
pub fn layout_sample() -> RecorderState {
    let binning = Binning {
        z0: 0.5,
        height: 0.5,
        bins: 1,
        small: vec![1],
        density: vec![0.5],
        tracer_mean: 0.5,
        tracer_small: true,
        spheres_per_bin: 0.5,
        solid_volume: 0.5,
        d_small: 0.5,
        d_large: 0.5,
        g_normal: 0.5,
    };
    let row = RowRec {
        t: 0.5,
        y: 0.5,
        c: 0.5,
        c_err: 0.5,
        gamma_dot: 0.5,
        temperature: 0.5,
        vx: 0.5,
        phi: 0.5,
        boundary: 0.5,
        p: 0.5,
        inertial: 0.5,
        w_s: 0.5,
        d_msd: 0.5,
    };
    let sample = Sample {
        t: 0.5,
        is: 0.5,
        rsd: 0.5,
        one_minus_lacey: 0.5,
        gamma_dot: 0.5,
        u_mean: 0.5,
        u_surface: 0.5,
        volume_in_range: 0.5,
        surface: 0.5,
    };
    RecorderState {
        geometry: Geometry {
            z0: 0.5,
            z_place_lo: 0.5,
            z_place_hi: 0.5,
            box_height: 0.5,
            base_count: 1,
        },
        binning: binning.clone(),
        rows: vec![row],
        samples: vec![sample],
        vtk: vec![(0.5, "particles_000000.vtp".into())],
        windows_done: 1,
        wall_s: 0.5,
        dt: 0.5,
        series: vec![vec![0.5]],
        study: vec![StudyState {
            width: 0.5,
            binning,
            rows: vec![row],
            series: vec![vec![0.5]],
        }],
        flowing_start: (1, 0.5),
        flowing_end: (1, 0.5),
        particles: 1,
        steps: 1,
        window: Window::default(),
    }
}
