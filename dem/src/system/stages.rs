//! Wall time per stage of the step loop and of the neighbour-list build, the profile behind
//! the two-thread figures of docs/performance.md ("Where the second thread loses").
//!
//! The clocks are read a few times per step and per build (tens of nanoseconds each against
//! a step of milliseconds); they never feed back into the arithmetic, so results do not depend
//! on them.

use serde::Serialize;
use std::time::Instant;

/// Seconds spent per stage since the system was built (or since
/// [`super::System::reset_stage_times`]). The list-build stages run on the calling thread
/// (with rayon inside `find_pairs` and `build_list`); the step stages are per team thread.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Periodic wrapping and, every `reorder_interval` builds, the spatial reordering [s].
    pub wrap_reorder: f64,
    /// Filling the cell grid [s].
    pub grid_fill: f64,
    /// The cell scan for pairs closer than the cut-off plus skin (rayon) [s].
    pub find_pairs: f64,
    /// The new list with the histories carried over (rayon) [s].
    pub build_list: f64,
    /// The split into thread ranges and the cross-pair bookkeeping [s].
    pub partition: f64,
    /// Segment set-up, spawning and joining the team, as seen by the calling thread
    /// (a segment's wall time less thread 0's own step loop) [s].
    pub team_start_join: f64,
    /// Per team thread (index = range), summed over all segments.
    pub threads: Vec<ThreadTimes>,
}

/// Seconds one team thread spent per stage of its step loop.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ThreadTimes {
    /// Half kick and drift of the thread's range.
    pub drift: f64,
    /// Waiting at the barrier after the drift, and reading the displacement reduction.
    pub wait_drift: f64,
    /// Pass A: the thread's share of the cross pairs.
    pub pass_a: f64,
    /// Waiting at the barrier after pass A.
    pub wait_a: f64,
    /// Pass B: the range's own pairs, walls, gravity, second half kick.
    pub pass_b: f64,
    /// Waiting at the barrier after pass B, the report reduction and the wall work.
    pub wait_b: f64,
    /// CPU time of the thread in pass B (its own clock, so time the thread was descheduled
    /// is not counted: on a shared machine this, not `pass_b`, shows the load balance).
    pub pass_b_cpu: f64,
    /// CPU time of the thread in its whole step loop (spinning at barriers included).
    pub loop_cpu: f64,
}

impl ThreadTimes {
    /// All stages [s].
    pub fn total(&self) -> f64 {
        self.drift + self.wait_drift + self.pass_a + self.wait_a + self.pass_b + self.wait_b
    }

    /// Adds `o` stage by stage.
    pub(crate) fn add(&mut self, o: &ThreadTimes) {
        self.drift += o.drift;
        self.wait_drift += o.wait_drift;
        self.pass_a += o.pass_a;
        self.wait_a += o.wait_a;
        self.pass_b += o.pass_b;
        self.wait_b += o.wait_b;
        self.pass_b_cpu += o.pass_b_cpu;
        self.loop_cpu += o.loop_cpu;
    }
}

impl StageTimes {
    /// The list-build stages together [s].
    pub fn build(&self) -> f64 {
        self.wrap_reorder + self.grid_fill + self.find_pairs + self.build_list + self.partition
    }

    /// Adds one segment's per-thread times.
    pub(crate) fn add_threads(&mut self, seg: &[ThreadTimes]) {
        if self.threads.len() < seg.len() {
            self.threads.resize(seg.len(), ThreadTimes::default());
        }
        for (a, b) in self.threads.iter_mut().zip(seg) {
            a.add(b);
        }
    }
}

/// A lap clock: each [`Lap::lap`] returns the seconds since the previous one.
pub(crate) struct Lap(Instant);

impl Lap {
    pub fn start() -> Self {
        Self(Instant::now())
    }

    /// Seconds since the last lap (or the start); starts the next lap.
    pub fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        s
    }
}

/// CPU time of the calling thread [s] (`CLOCK_THREAD_CPUTIME_ID`; 0 where unavailable).
#[allow(unsafe_code)]
pub(crate) fn thread_cpu() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable timespec; the call only writes it.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        if rc == 0 {
            return ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64;
        }
    }
    0.0
}
