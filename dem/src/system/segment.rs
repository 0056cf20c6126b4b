//! A segment of steps between two neighbour-list builds, run on a fixed team of threads
//! (one per particle range) that meet at barriers; see the module doc of [`super`] for the
//! scheme and [`Team`] for which pass writes what.

use super::System;
use super::displacement::Displacements;
use super::forces::{Ctx, Fixed, RangeMut, Report, pass_b};
use super::stages::{Lap, ThreadTimes, thread_cpu};
use crate::boundary::SimBox;
use crate::contact::{ContactForce, ContactHistory, NormalForce, PlasticMemory, RollingResistance};
use crate::detection::verlet::{BLOCK, Partition};
use crate::error::Result;
use crate::integrate;
use crate::mesh::contact::MeshContact;
use crate::particles::ParticleKind;
use crate::team::{Barrier, PoisonOnPanic, Shared};
use crate::walls::{Motion, MotionAt, Plane};
use nalgebra::Vector3;
use std::sync::Mutex;

type V3 = Vector3<f64>;

impl<N: NormalForce, R: RollingResistance> System<N, R> {
    /// Runs up to `steps` steps on a team of [`System::step_threads`] threads, one per
    /// particle range, until a neighbour-list rebuild is due or a guard trips; with
    /// `forces_first` it first computes the forces of the current (already drifted) state.
    /// Returns the number of drifts done and why it stopped.
    pub(super) fn segment(
        &mut self,
        steps: u64,
        forces_first: bool,
        kick: bool,
    ) -> (u64, SegmentEnd) {
        let mut clock = Lap::start();
        let n = self.p.len();
        let want = self.step_threads();
        if self.partition.ranges.is_empty() || self.partition.want != want {
            let contacts = if want > 1 && self.contact_weight > 0.0 {
                self.contacts_per_block()
            } else {
                Vec::new()
            };
            self.partition = Partition::new(n, &self.list, want, &contacts, self.contact_weight);
            self.stage_times.partition += clock.lap();
        }
        self.cross_buf.resize(self.partition.cross.len(), None);
        self.block_work.resize(n.div_ceil(BLOCK), 0.0);
        let nt = self.partition.ranges.len();
        let plastic = self.law.normal.keeps_memory();
        let p = &mut self.p;
        let team = Team {
            part: &self.partition,
            pos: Shared::new(&mut p.position),
            vel: Shared::new(&mut p.velocity),
            omega: Shared::new(&mut p.angular_velocity),
            force: Shared::new(&mut p.force),
            torque: Shared::new(&mut p.torque),
            spring: Shared::new(&mut self.list.spring),
            plastic_mem: Shared::new(&mut self.list.plastic),
            plane_spring: Shared::new(&mut self.plane_spring),
            plane_plastic: Shared::new(&mut self.plane_plastic),
            mesh_contacts: Shared::new(&mut self.mesh_contacts),
            cross_buf: Shared::new(&mut self.cross_buf),
            block_work: Shared::new(&mut self.block_work),
            fixed: Fixed {
                radius: &p.radius,
                icm: &p.inv_contact_mass,
                mat: &p.material,
                kind: &p.kind,
                mass: &p.mass,
                inertia: &p.inertia,
                li: &self.list.i,
                lj: &self.list.j,
                lshift: &self.list.shift,
                row_start: &self.list.row_start,
                shifts: &self.shifts,
                materials: &self.materials,
                law: &self.law,
                gravity: self.gravity,
                dt: self.params.dt,
                hist_dt: if kick { self.params.dt } else { 0.0 },
                overlap_limit: self.params.overlap_limit,
                plastic,
                meshes: &self.meshes,
                counts_work: &self.work_mask,
            },
            refp: &p.reference_position,
            image: &p.image,
            ref_pos: &self.ref_pos,
            planes: &self.planes,
            motions: &self.motions,
            sbox: self.sbox,
            skin: self.params.skin,
            kick,
            stop_after_drift: self.stop_after_drift,
            barrier: Barrier::new(nt),
            slots: (0..nt).map(|_| Mutex::new(Slot::default())).collect(),
            times: (0..nt)
                .map(|_| Mutex::new(ThreadTimes::default()))
                .collect(),
        };
        let start = (self.time, self.step, self.wall_work);
        let out = if nt == 1 {
            team.body(0, start, steps, forces_first)
        } else {
            std::thread::scope(|s| {
                let team = &team;
                for t in 1..nt {
                    s.spawn(move || team.body(t, start, steps, forces_first));
                }
                team.body(0, start, steps, forces_first)
            })
        };
        let (done, end, (time, step, wall_work)) = out;
        let times: Vec<ThreadTimes> = team
            .times
            .into_iter()
            .map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()))
            .collect();
        let own = times[0].total();
        self.stage_times.add_threads(&times);
        self.stage_times.team_start_join += (clock.lap() - own).max(0.0);
        self.time = time;
        self.step = step;
        self.wall_work = wall_work;
        (done, end)
    }

    /// The number of listed pairs in contact (overlapping now) per [`BLOCK`] of first
    /// particles: the expensive pairs of pass B, which the partition weighs more.
    fn contacts_per_block(&self) -> Vec<u32> {
        use rayon::prelude::*;
        let n = self.p.len();
        let (pos, rad, l) = (&self.p.position, &self.p.radius, &self.list);
        (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let (q0, q1) = (
                    l.row_start[b * BLOCK] as usize,
                    l.row_start[((b + 1) * BLOCK).min(n)] as usize,
                );
                (q0..q1)
                    .filter(|&q| {
                        let (i, j) = (l.i[q] as usize, l.j[q] as usize);
                        let d = pos[i] - pos[j] - self.shifts[l.shift[q] as usize];
                        let rs = rad[i] + rad[j];
                        d.norm_squared() < rs * rs
                    })
                    .count() as u32
            })
            .collect()
    }

    /// One drift (first half kick and drift of every particle, walls to their prescribed
    /// state), stopping before the forces: the decomposed run (`crate::parallel`) decides on
    /// the list rebuild from the displacements of all ranks, then calls
    /// [`System::compute_forces`] with the kick. The two together are one step of
    /// [`System::step`] whatever the rebuild decision.
    pub(crate) fn drift_only(&mut self) -> Result<()> {
        self.stop_after_drift = true;
        let (_, end) = self.segment(1, false, true);
        self.stop_after_drift = false;
        match end {
            SegmentEnd::Drift { particle, axis } => Err(self.drift_error(particle as usize, axis)),
            _ => Ok(()),
        }
    }

    /// Computes forces and torques at the current positions; with `kick`, applies the second
    /// half kick. Without it (set-up), histories are evaluated with a zero increment.
    pub(crate) fn compute_forces(&mut self, kick: bool) -> Result<()> {
        match self.segment(0, true, kick).1 {
            SegmentEnd::Forces(r) => self.check(r),
            _ => Ok(()),
        }
    }
}

/// The walls' states of one step: each plane with its point and its motion at this step (the
/// velocity of its surface at a contact point), each mesh's motion (evaluated once per step,
/// not per sphere).
pub(crate) struct WallStates {
    planes: Vec<(Plane, V3, MotionAt)>,
    meshes: Vec<MotionAt>,
}

/// Why a segment of steps stopped.
#[derive(Debug, Clone, Copy)]
pub(super) enum SegmentEnd {
    /// All requested steps are done.
    Done,
    /// After the last step's drift two particles may have approached by the skin: the list
    /// must be rebuilt before its forces are computed.
    Rebuild,
    /// The drift put `particle` outside a non-periodic `axis` (3: not finite).
    Drift { particle: u64, axis: usize },
    /// A force pass tripped a guard.
    Forces(Report),
}

/// What each thread publishes at a barrier.
#[derive(Debug, Clone, Copy)]
struct Slot {
    /// The displacements of the thread's range since the list build.
    disp: Displacements,
    /// First particle out of bounds and the axis (3: not finite), `u64::MAX` if none.
    bad: (u64, usize),
    /// Guards of the force passes.
    report: Report,
}

impl Default for Slot {
    fn default() -> Self {
        Self {
            disp: Displacements::NONE,
            bad: (u64::MAX, 0),
            report: Report::NONE,
        }
    }
}

/// Everything a segment's threads share. Arrays wrapped in [`Shared`] are written by the
/// thread that owns a particle range; the pass discipline is:
///
/// | pass | writes (own range only) | reads |
/// | --- | --- | --- |
/// | drift | position, velocity, angular velocity | own force, torque |
/// | A (cross pairs) | springs and cross slots of an equal share of the cross pairs | all positions and velocities |
/// | B (own pairs) | force, torque, velocity, angular velocity, springs, plane springs, mesh contacts, block work | own positions, all cross slots |
///
/// with a barrier after each pass, so no element is written in a pass in which another
/// thread reads it. After the barrier that ends pass B, thread 0 reads all block work, which
/// only pass B (after two more barriers) writes again.
struct Team<'a, N, R> {
    part: &'a Partition,
    pos: Shared<'a, V3>,
    vel: Shared<'a, V3>,
    omega: Shared<'a, V3>,
    force: Shared<'a, V3>,
    torque: Shared<'a, V3>,
    spring: Shared<'a, V3>,
    plastic_mem: Shared<'a, PlasticMemory>,
    plane_spring: Shared<'a, V3>,
    plane_plastic: Shared<'a, PlasticMemory>,
    mesh_contacts: Shared<'a, Vec<MeshContact>>,
    cross_buf: Shared<'a, Option<ContactForce>>,
    block_work: Shared<'a, f64>,
    fixed: Fixed<'a, N, R>,
    refp: &'a [V3],
    image: &'a [[i32; 3]],
    ref_pos: &'a [V3],
    planes: &'a [Plane],
    motions: &'a [Motion],
    sbox: SimBox,
    skin: f64,
    kick: bool,
    /// Return after the drift as if a rebuild were due (see [`System::drift_only`]).
    stop_after_drift: bool,
    barrier: Barrier,
    slots: Vec<Mutex<Slot>>,
    /// Each thread's stage clocks, stored when its step loop returns.
    times: Vec<Mutex<ThreadTimes>>,
}

/// Time, step count and wall work carried through a segment.
type Clock = (f64, u64, f64);

// The passes hand out references into `Shared` arrays under the discipline documented on
// `Team`; every unsafe block names the pass it belongs to.
#[allow(unsafe_code)]
impl<N: NormalForce, R: RollingResistance> Team<'_, N, R> {
    fn slot(&self, t: usize) -> std::sync::MutexGuard<'_, Slot> {
        self.slots[t].lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The step loop of thread `t` (range `t`). All threads return the same step count and
    /// end; only thread 0 accumulates the wall work, so its return is the segment's result.
    fn body(
        &self,
        t: usize,
        start: Clock,
        steps: u64,
        forces_first: bool,
    ) -> (u64, SegmentEnd, Clock) {
        let mut tt = ThreadTimes::default();
        let c0 = thread_cpu();
        let out = self.step_loop(t, start, steps, forces_first, &mut tt);
        tt.loop_cpu = thread_cpu() - c0;
        *self.times[t].lock().unwrap_or_else(|e| e.into_inner()) = tt;
        out
    }

    /// The step loop of [`Self::body`], adding its stage times to `tt`.
    fn step_loop(
        &self,
        t: usize,
        (mut time, mut step, mut wall_work): Clock,
        steps: u64,
        forces_first: bool,
        tt: &mut ThreadTimes,
    ) -> (u64, SegmentEnd, Clock) {
        // a panic here must not leave the other threads waiting at a barrier
        let _guard = PoisonOnPanic(&self.barrier);
        let mut clock = Lap::start();
        let nt = self.slots.len();
        let mut done = 0u64;
        let mut pending = forces_first;
        let mut walls = WallStates {
            planes: Vec::with_capacity(self.planes.len()),
            meshes: Vec::with_capacity(self.fixed.meshes.len()),
        };
        let mut motion_state: Vec<MotionAt> = Vec::with_capacity(self.motions.len());
        loop {
            if !pending {
                if done == steps {
                    return (done, SegmentEnd::Done, (time, step, wall_work));
                }
                let t_new = time + self.fixed.dt;
                // SAFETY: drift pass, own range only (see `Team`); barrier below.
                motion_state.clear();
                motion_state.extend(self.motions.iter().map(|m| m.at(t_new)));
                let (disp, bad) = unsafe { self.drift(t, &motion_state) };
                {
                    let mut s = self.slot(t);
                    s.disp = disp;
                    s.bad = bad;
                }
                time = t_new;
                step += 1;
                done += 1;
                tt.drift += clock.lap();
                self.barrier.wait();
                let (mut gdisp, mut gbad) = (Displacements::NONE, (u64::MAX, 0usize));
                for u in 0..nt {
                    let s = self.slot(u);
                    gdisp = gdisp.merge(s.disp);
                    gbad = gbad.min(s.bad);
                }
                tt.wait_drift += clock.lap();
                if gbad.0 != u64::MAX {
                    return (
                        done,
                        SegmentEnd::Drift {
                            particle: gbad.0,
                            axis: gbad.1,
                        },
                        (time, step, wall_work),
                    );
                }
                if gdisp.needs_rebuild(self.skin) || self.stop_after_drift {
                    return (done, SegmentEnd::Rebuild, (time, step, wall_work));
                }
            }
            pending = false;
            walls.planes.clear();
            walls.planes.extend(
                self.planes
                    .iter()
                    .map(|pl| (*pl, pl.point_at(time), pl.motion.at(time))),
            );
            walls.meshes.clear();
            walls
                .meshes
                .extend(self.fixed.meshes.iter().map(|m| m.motion.at(time)));
            // SAFETY: pass A, see `Team`; barrier below.
            let rep_a = unsafe { self.pass_a(t, &walls) };
            tt.pass_a += clock.lap();
            self.barrier.wait();
            tt.wait_a += clock.lap();
            let cb = thread_cpu();
            // SAFETY: pass B, see `Team`; barrier below.
            let rep_b = unsafe { self.pass_b(t, &walls) };
            self.slot(t).report = Report::merge(rep_a, rep_b);
            tt.pass_b += clock.lap();
            tt.pass_b_cpu += thread_cpu() - cb;
            self.barrier.wait();
            let mut report = Report::NONE;
            for u in 0..nt {
                report = Report::merge(report, self.slot(u).report);
            }
            if self.kick && t == 0 {
                // SAFETY: only pass B writes block work, two barriers from here.
                let w = unsafe { self.block_work.all() };
                wall_work += w.iter().sum::<f64>() * self.fixed.dt;
            }
            tt.wait_b += clock.lap();
            if report.any() {
                return (done, SegmentEnd::Forces(report), (time, step, wall_work));
            }
        }
    }

    /// Read-only context of the force passes.
    ///
    /// # Safety
    /// No thread writes positions until the caller's next barrier.
    unsafe fn ctx<'b>(&'b self, walls: &'b WallStates) -> Ctx<'b, N, R> {
        Ctx {
            // SAFETY: the caller's promise.
            pos: unsafe { self.pos.all() },
            plane_state: &walls.planes,
            mesh_state: &walls.meshes,
            fixed: &self.fixed,
        }
    }

    /// Half kick and drift of range `t`; walls to their prescribed state (`motions`: each
    /// motion at the new time).
    /// Returns the extremes of the range's displacements since the list build and the first
    /// particle out of bounds.
    ///
    /// # Safety
    /// Drift pass of the discipline of [`Team`].
    unsafe fn drift(&self, t: usize, motions: &[MotionAt]) -> (Displacements, (u64, usize)) {
        let (a, b) = self.part.ranges[t];
        let (dt, half) = (self.fixed.dt, 0.5 * self.fixed.dt);
        let sbox = &self.sbox;
        let lengths = sbox.lengths();
        // SAFETY: own range, written only by this thread in this pass.
        let (xs, vs, ws) = unsafe {
            (
                self.pos.range_mut(a, b),
                self.vel.range_mut(a, b),
                self.omega.range_mut(a, b),
            )
        };
        // SAFETY: forces and torques are written only in pass B.
        let (force, torque) = unsafe { (self.force.all(), self.torque.all()) };
        let mut disp = Displacements::NONE;
        let mut bad = (u64::MAX, 0usize);
        for (o, ((x, v), w)) in xs
            .iter_mut()
            .zip(vs.iter_mut())
            .zip(ws.iter_mut())
            .enumerate()
        {
            let k = a + o;
            match self.fixed.kind[k] {
                ParticleKind::Free => {
                    integrate::half_kick(
                        v,
                        w,
                        &force[k],
                        &torque[k],
                        self.fixed.mass[k],
                        self.fixed.inertia[k],
                        half,
                    );
                    integrate::drift(x, v, dt);
                    if !(x[0].is_finite() && x[1].is_finite() && x[2].is_finite()) {
                        bad = bad.min((k as u64, 3));
                    }
                    for ax in 0..3 {
                        if !sbox.periodic[ax] && (x[ax] < sbox.lo[ax] || x[ax] > sbox.hi[ax]) {
                            bad = bad.min((k as u64, ax));
                        }
                    }
                }
                ParticleKind::Wall { motion } => {
                    let im = self.image[k];
                    let shift = V3::new(
                        im[0] as f64 * lengths[0],
                        im[1] as f64 * lengths[1],
                        im[2] as f64 * lengths[2],
                    );
                    (*x, *v, *w) =
                        integrate::prescribed(&motions[motion as usize], self.refp[k], shift);
                }
            }
            disp.add(&(*x - self.ref_pos[k]));
        }
        (disp, bad)
    }

    /// Pass A, share `t` of `nt`: an equal share of all cross pairs (second particle in a
    /// later range) into their buffer slots, whichever range they belong to.
    ///
    /// # Safety
    /// Pass A of the discipline of [`Team`].
    unsafe fn pass_a(&self, t: usize, walls: &WallStates) -> Report {
        let part = self.part;
        let (nc, nt) = (part.cross.len(), self.slots.len());
        let (c0, c1) = (nc * t / nt, nc * (t + 1) / nt);
        let mut rep = Report::NONE;
        if c0 == c1 {
            return rep;
        }
        // SAFETY: positions and velocities are read-only in pass A; the springs of this
        // share's pairs and its cross slots are written only by this thread.
        let (ctx, vel, omega, buf) = unsafe {
            (
                self.ctx(walls),
                self.vel.all(),
                self.omega.all(),
                self.cross_buf.range_mut(c0, c1),
            )
        };
        for (slot, &pq) in buf.iter_mut().zip(&part.cross[c0..c1]) {
            let q = pq as usize;
            // SAFETY: pair `q` is in this share only (see above).
            let history = unsafe {
                ContactHistory {
                    spring: self.spring.get_mut(q),
                    plastic: if self.fixed.plastic {
                        Some(self.plastic_mem.get_mut(q))
                    } else {
                        None
                    },
                }
            };
            *slot = ctx.pair(q, vel, omega, history, &mut rep.bad_pair);
        }
        rep
    }

    /// Pass B of range `t` (see [`pass_b`]).
    ///
    /// # Safety
    /// Pass B of the discipline of [`Team`].
    unsafe fn pass_b(&self, t: usize, walls: &WallStates) -> Report {
        let part = self.part;
        let (a, b) = part.ranges[t];
        let (p0, p1) = (
            self.fixed.row_start[a] as usize,
            self.fixed.row_start[b] as usize,
        );
        let np = self.planes.len();
        // SAFETY: everything mutable here belongs to range `t`; positions and cross slots
        // are read-only in pass B.
        let (ctx, buf, mut rg) = unsafe {
            (
                self.ctx(walls),
                self.cross_buf.all(),
                RangeMut {
                    start: a,
                    end: b,
                    pair0: p0,
                    force: self.force.range_mut(a, b),
                    torque: self.torque.range_mut(a, b),
                    vel: self.vel.range_mut(a, b),
                    omega: self.omega.range_mut(a, b),
                    spring: self.spring.range_mut(p0, p1),
                    plastic: if self.fixed.plastic {
                        self.plastic_mem.range_mut(p0, p1)
                    } else {
                        self.plastic_mem.range_mut(0, 0)
                    },
                    plane_spring: self.plane_spring.range_mut(a * np, b * np),
                    plane_plastic: if self.fixed.plastic {
                        self.plane_plastic.range_mut(a * np, b * np)
                    } else {
                        self.plane_plastic.range_mut(0, 0)
                    },
                    mesh_contacts: self.mesh_contacts.range_mut(a, b),
                    work: self.block_work.range_mut(a / BLOCK, b.div_ceil(BLOCK)),
                    cross: &part.cross[part.cross_start[t]..part.cross_start[t + 1]],
                    cross0: part.cross_start[t],
                    incoming: &part.incoming[part.incoming_start[t]..part.incoming_start[t + 1]],
                },
            )
        };
        rg.work.iter_mut().for_each(|w| *w = 0.0);
        pass_b(&ctx, &mut rg, buf, self.kick, np)
    }
}
