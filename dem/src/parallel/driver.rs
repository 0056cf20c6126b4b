//! [`Decomposed`]: a system split over ranks, stepped in lockstep (see the module doc of
//! [`super`] for the scheme).

use super::Comm;
use super::layout::{Layout, ProcGrid, decomposition};
use super::record::{Dec, Enc, PairRec, Part};
use crate::contact::{NormalForce, NormalModel, PlasticMemory, RollingModel, RollingResistance};
use crate::detection::grid::Grid;
use crate::detection::verlet::{PairList, Partition};
use crate::error::{DemError, Result};
use crate::particles::Particles;
use crate::system::displacement::Displacements;
use crate::system::{REMOVED_ID, System};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::path::Path;
use std::time::{Duration, Instant};

type V3 = Vector3<f64>;
type PairMap = HashMap<(u64, u64), (V3, PlasticMemory)>;

/// Where the time of a rank's steps went, and how much it sent (for the performance
/// model in docs/performance.md).
#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    /// Steps done.
    pub steps: u64,
    /// List rebuilds (each with migration and a new halo).
    pub rebuilds: u64,
    /// Drift, forces and kick of the local system.
    pub compute: Duration,
    /// The per-step ghost update (velocities, forces, torques).
    pub halo: Duration,
    /// The reductions (rebuild decision, guards).
    pub reduce: Duration,
    /// Migration, new halo and local list build at rebuilds.
    pub rebuild: Duration,
    /// Words (8 bytes) this rank sent in ghost updates.
    pub halo_words: u64,
}

/// A [`System`] decomposed over the ranks of `C`: this rank's local system (owned spheres and
/// ghosts) and the bookkeeping of the halo. Every rank calls the same methods in the same
/// order (they are collective).
#[derive(Debug)]
pub struct Decomposed<C: Comm, N = NormalModel, R = RollingModel> {
    comm: C,
    layout: Layout,
    sys: System<N, R>,
    /// Local index -> global id (ascending).
    gid: Vec<u64>,
    /// Local index -> owned here.
    owned: Vec<bool>,
    /// Per rank: owned spheres (local indices) it holds as ghosts, ascending.
    send: Vec<Vec<u32>>,
    /// Per rank: ghosts (local indices) it owns, ascending.
    recv: Vec<Vec<u32>>,
    /// Length of the global stable-id table (ids of removed spheres included).
    id_table_len: usize,
    /// The wall work when the run was split: each rank adds the work on its owned spheres.
    work_base: f64,
    timings: Timings,
}

impl<C: Comm, N: NormalForce + Clone, R: RollingResistance + Clone> Decomposed<C, N, R> {
    /// Splits `global` (the same system on every rank, e.g. from the same set-up or the same
    /// checkpoint) over the ranks of `comm`, on the processor grid `dims` or on one chosen
    /// like LAMMPS `processors * * 1` ([`ProcGrid::choose`]).
    ///
    /// The serial engine sums the forces of a sphere in its internal order, the decomposed
    /// run in global-id order (it never reorders spheres spatially): for a `global` in id
    /// order, built with [`crate::SystemBuilder::reorder_interval`]`(0)`, the result is
    /// bitwise that of `global.run`; otherwise the histories are turned to the id order and
    /// the run agrees with the serial one to rounding (and bitwise across rank counts).
    pub fn new(mut global: System<N, R>, comm: C, dims: Option<[usize; 3]>) -> Result<Self> {
        global.params.reorder_interval = 0;
        let size = comm.size();
        let r_max = global.p.radius.iter().cloned().fold(0.0, f64::max);
        let halo = 2.0 * r_max + global.params.skin;
        let grid = match dims {
            Some(d) => ProcGrid::given(d, &global.sbox, size, halo)?,
            None => ProcGrid::choose(&global.sbox, size, halo)?,
        };
        let layout = Layout::new(grid, global.sbox, halo);
        let me = comm.rank();
        let plastic = global.law.normal.keeps_memory();
        let mut parts = Vec::new();
        let mut gr = Vec::new();
        for k in 0..global.p.len() {
            let x = global.ref_pos[k];
            let owned = layout.owner(&x) == me;
            if !owned {
                layout.ghost_ranks(&x, &mut gr);
                if !gr.contains(&me) {
                    continue;
                }
            }
            parts.push(part_of(&global, k, global.p.id[k], owned));
        }
        let mut pairs = PairMap::new();
        for q in 0..global.list.len() {
            if let Some((s, m)) = history(&global.list, q, plastic) {
                let (a, b) = (
                    global.p.id[global.list.i[q] as usize],
                    global.p.id[global.list.j[q] as usize],
                );
                // the spring is the force on the pair's first sphere: on the other, reversed
                if a < b {
                    pairs.insert((a, b), (s, m));
                } else {
                    pairs.insert((b, a), (-s, m));
                }
            }
        }
        let id_table_len = global.index_of_id.len();
        let work_base = global.wall_work;
        let n_builds = global.n_builds;
        let mut sys = global;
        let (gid, owned) = assemble(&mut sys, parts, &pairs, n_builds, None);
        let mut d = Self {
            comm,
            layout,
            sys,
            gid,
            owned,
            send: vec![Vec::new(); size],
            recv: vec![Vec::new(); size],
            id_table_len,
            work_base,
            timings: Timings::default(),
        };
        d.halo_lists();
        Ok(d)
    }

    /// The layout (processor grid, halo width).
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// This rank's local system: its owned spheres and ghosts, in global-id order, with
    /// local ids `0..n` ([`Decomposed::global_id`] maps them back).
    pub fn local(&self) -> &System<N, R> {
        &self.sys
    }

    /// The global id of local sphere `k`.
    pub fn global_id(&self, k: usize) -> u64 {
        self.gid[k]
    }

    /// Whether local sphere `k` is owned by this rank (else a ghost).
    pub fn is_owned(&self, k: usize) -> bool {
        self.owned[k]
    }

    /// Number of spheres this rank owns.
    pub fn owned_count(&self) -> usize {
        self.owned.iter().filter(|&&o| o).count()
    }

    /// Number of ghosts on this rank.
    pub fn ghost_count(&self) -> usize {
        self.owned.len() - self.owned_count()
    }

    /// The communicator.
    pub fn comm(&self) -> &C {
        &self.comm
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.sys.time
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.sys.step
    }

    /// Where this rank's time went so far.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Runs `n` steps.
    pub fn run(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// One step on every rank: drift, the rebuild decision over all ranks (migration and a
    /// new halo if due), forces and kick, then the ghosts' velocities, forces and torques
    /// from their owners.
    pub fn step(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let local = if self.sys.p.is_empty() {
            self.sys.time += self.sys.params.dt;
            self.sys.step += 1;
            Ok(())
        } else {
            self.sys.drift_only()
        };
        let mut disp = Displacements::NONE;
        for (k, x) in self.sys.p.position.iter().enumerate() {
            if self.owned[k] {
                disp.add(&(*x - self.sys.ref_pos[k]));
            }
        }
        let t1 = Instant::now();
        let mut words = disp.to_words().to_vec();
        words.push(local.is_err() as u64);
        let g = self.comm.max_u64s(&words);
        let t2 = Instant::now();
        self.timings.compute += t1 - t0;
        self.timings.reduce += t2 - t1;
        self.collective(local, g[7])?;
        if Displacements::from_words(&g[..7]).needs_rebuild(self.sys.params.skin) {
            self.redistribute();
            self.timings.rebuilds += 1;
        }
        let t3 = Instant::now();
        let local = if self.sys.p.is_empty() {
            Ok(())
        } else {
            self.sys.compute_forces(true)
        };
        let t4 = Instant::now();
        // the guard of the force pass travels with the ghost update (one word to every rank)
        let any = self.update_ghosts(local.is_err());
        let t5 = Instant::now();
        self.collective(local, any as u64)?;
        self.timings.rebuild += t3 - t2;
        self.timings.compute += t4 - t3;
        self.timings.halo += t5 - t4;
        self.timings.steps += 1;
        Ok(())
    }

    /// The outcome of a collective stage: this rank's error (with global ids), or the note
    /// that another rank failed (`any`: some rank failed).
    fn collective(&self, local: Result<()>, any: u64) -> Result<()> {
        match local {
            Err(e) => Err(self.with_global_ids(e)),
            Ok(()) if any != 0 => Err(decomposition(format!(
                "another rank stopped at step {} (t = {:e} s); its error is reported there",
                self.sys.step, self.sys.time
            ))),
            Ok(()) => Ok(()),
        }
    }

    /// Maps the local ids of an engine error to global ids.
    fn with_global_ids(&self, e: DemError) -> DemError {
        let g = |id: u64| {
            if id == u64::MAX {
                id
            } else {
                self.gid[id as usize]
            }
        };
        match e {
            DemError::NonFinite {
                id,
                quantity,
                step,
                time,
            } => DemError::NonFinite {
                id: g(id),
                quantity,
                step,
                time,
            },
            DemError::LeftBox {
                id,
                axis,
                coordinate,
                lo,
                hi,
                step,
                time,
            } => DemError::LeftBox {
                id: g(id),
                axis,
                coordinate,
                lo,
                hi,
                step,
                time,
            },
            DemError::ExcessiveOverlap {
                id_a,
                id_b,
                ratio,
                limit,
                step,
                time,
            } => DemError::ExcessiveOverlap {
                id_a: g(id_a),
                id_b: g(id_b),
                ratio,
                limit,
                step,
                time,
            },
            e => e,
        }
    }

    /// Owners send their ghosts' copies velocity, angular velocity, force and torque (the
    /// positions need not travel: the next drift of a ghost is then its owner's), each
    /// message led by `failed` (this rank's force pass tripped a guard). Returns whether
    /// any rank failed (then the ghosts are left as they are).
    fn update_ghosts(&mut self, failed: bool) -> bool {
        let size = self.comm.size();
        let p = &self.sys.p;
        let mut send = Vec::with_capacity(size);
        for list in &self.send {
            let mut e = Enc(Vec::with_capacity(12 * list.len() + 1));
            e.u(failed as u64);
            for &k in list {
                let k = k as usize;
                for v in [
                    &p.velocity[k],
                    &p.angular_velocity[k],
                    &p.force[k],
                    &p.torque[k],
                ] {
                    e.v3(v);
                }
            }
            self.timings.halo_words += e.0.len() as u64;
            send.push(e.0);
        }
        let lens: Vec<usize> = self.recv.iter().map(|r| 12 * r.len() + 1).collect();
        let got = self.comm.exchange_known(send, &lens);
        if got.iter().any(|w| w[0] != 0) {
            return true;
        }
        let p = &mut self.sys.p;
        for (s, words) in got.iter().enumerate() {
            let mut d = Dec::new(&words[1..]);
            for &k in &self.recv[s] {
                let k = k as usize;
                p.velocity[k] = d.v3();
                p.angular_velocity[k] = d.v3();
                p.force[k] = d.v3();
                p.torque[k] = d.v3();
            }
        }
        false
    }

    /// The per-rank send and receive lists of the ghost updates, from the positions of the
    /// last build (the same on owner and receiver, so both order them alike).
    fn halo_lists(&mut self) {
        let size = self.comm.size();
        self.send = vec![Vec::new(); size];
        self.recv = vec![Vec::new(); size];
        let mut gr = Vec::new();
        for k in 0..self.sys.p.len() {
            let x = self.sys.ref_pos[k];
            if self.owned[k] {
                self.layout.ghost_ranks(&x, &mut gr);
                for &r in &gr {
                    self.send[r].push(k as u32);
                }
            } else {
                self.recv[self.layout.owner(&x)].push(k as u32);
            }
        }
    }

    /// The list rebuild across ranks: wrap, send every owned sphere to its new owner and to
    /// the ranks that need it as a ghost, each pair history (kept by the owner of the lower
    /// id) to the owners of both spheres, then build the local list and the halo lists.
    fn redistribute(&mut self) {
        let size = self.comm.size();
        let sbox = self.sys.sbox;
        let p = &mut self.sys.p;
        for k in 0..p.len() {
            let (y, img) = sbox.wrap(p.position[k]);
            if img != [0, 0, 0] {
                p.position[k] = y;
                for (c, d) in p.image[k].iter_mut().zip(img) {
                    *c += d;
                }
            }
        }
        let plastic = self.sys.law.normal.keeps_memory();
        let owner: Vec<usize> = p.position.iter().map(|x| self.layout.owner(x)).collect();
        let mut parts: Vec<Enc> = (0..size).map(|_| Enc::default()).collect();
        let mut n_parts = vec![0u64; size];
        let mut gr = Vec::new();
        for k in 0..self.sys.p.len() {
            if !self.owned[k] {
                continue;
            }
            let x = self.sys.p.position[k];
            let mut rec = part_of(&self.sys, k, self.gid[k], true);
            rec.ref_pos = x;
            parts[owner[k]].part(&rec);
            n_parts[owner[k]] += 1;
            rec.owned = false;
            self.layout.ghost_ranks(&x, &mut gr);
            for &r in &gr {
                parts[r].part(&rec);
                n_parts[r] += 1;
            }
        }
        let mut pairs: Vec<Enc> = (0..size).map(|_| Enc::default()).collect();
        let mut n_pairs = vec![0u64; size];
        let l = &self.sys.list;
        for q in 0..l.len() {
            let (i, j) = (l.i[q] as usize, l.j[q] as usize);
            if !self.owned[i] {
                continue;
            }
            if let Some((s, m)) = history(l, q, plastic) {
                let rec = (self.gid[i], self.gid[j], s, m);
                pairs[owner[i]].pair(&rec, plastic);
                n_pairs[owner[i]] += 1;
                if owner[j] != owner[i] {
                    pairs[owner[j]].pair(&rec, plastic);
                    n_pairs[owner[j]] += 1;
                }
            }
        }
        let send = (0..size)
            .map(|r| {
                let mut w = Vec::with_capacity(parts[r].0.len() + pairs[r].0.len() + 2);
                w.push(n_parts[r]);
                w.append(&mut parts[r].0);
                w.push(n_pairs[r]);
                w.append(&mut pairs[r].0);
                w
            })
            .collect();
        let got = self.comm.exchange(send);
        let (parts, pairs) = decode(&got, self.sys.planes.len(), plastic);
        let n_builds = self.sys.n_builds + 1;
        let (gid, owned) = assemble(&mut self.sys, parts, &pairs, n_builds, None);
        self.gid = gid;
        self.owned = owned;
        self.halo_lists();
    }

    /// The global system at rank 0 (`None` elsewhere): every owned sphere with its
    /// histories, in id order, the list of the last build with its histories: the state the
    /// serial run has at this step.
    pub fn gather(&self) -> Option<System<N, R>> {
        let plastic = self.sys.law.normal.keeps_memory();
        let mut e = Enc::default();
        e.f(self.sys.wall_work - self.work_base);
        e.u(self.owned_count() as u64);
        for k in 0..self.sys.p.len() {
            if self.owned[k] {
                e.part(&part_of(&self.sys, k, self.gid[k], true));
            }
        }
        let l = &self.sys.list;
        let recs: Vec<PairRec> = (0..l.len())
            .filter(|&q| self.owned[l.i[q] as usize])
            .filter_map(|q| {
                history(l, q, plastic)
                    .map(|(s, m)| (self.gid[l.i[q] as usize], self.gid[l.j[q] as usize], s, m))
            })
            .collect();
        e.u(recs.len() as u64);
        recs.iter().for_each(|r| e.pair(r, plastic));
        let mut got = self.comm.gather(e.0)?;
        // the wall work of the owned spheres of every rank, summed in rank order
        let mut work = self.work_base;
        for w in &mut got {
            work += f64::from_bits(w.remove(0));
        }
        let (parts, pairs) = decode(&got, self.sys.planes.len(), plastic);
        let mut g = self.sys.clone();
        g.wall_work = work;
        assemble(
            &mut g,
            parts,
            &pairs,
            self.sys.n_builds,
            Some(self.id_table_len),
        );
        Some(g)
    }
}

impl<C: Comm> Decomposed<C> {
    /// Writes a global checkpoint (the format of [`System::write_checkpoint`], independent of
    /// the rank count): gathered to rank 0, which writes it. Collective.
    pub fn write_checkpoint(&self, path: impl AsRef<Path>) -> Result<()> {
        let r = match self.gather() {
            Some(g) => g.write_checkpoint(path),
            None => Ok(()),
        };
        let failed = self.comm.broadcast(vec![r.is_err() as u64]);
        match r {
            Ok(()) if failed[0] != 0 => Err(decomposition(
                "rank 0 could not write the checkpoint; its error is reported there".into(),
            )),
            r => r,
        }
    }

    /// Reads a checkpoint (written by any rank count, or by the serial engine) on every rank
    /// and splits it over the ranks of `comm`. Collective.
    pub fn read_checkpoint(
        path: impl AsRef<Path>,
        comm: C,
        dims: Option<[usize; 3]>,
    ) -> Result<Self> {
        let s = System::read_checkpoint(path);
        let any = comm.max_u64s(&[s.is_err() as u64])[0];
        match s {
            Err(e) => Err(e),
            Ok(_) if any != 0 => Err(decomposition(
                "another rank could not read the checkpoint; its error is reported there".into(),
            )),
            Ok(s) => Self::new(s, comm, dims),
        }
    }
}

/// The command word of [`lead_advance`]'s broadcast: stop following.
const STOP: u64 = 0;
/// The command word of [`lead_advance`]'s broadcast: advance the state that follows.
const ADVANCE: u64 = 1;

/// For programs whose set-up, sampling and output stay on rank 0 (the case framework): on
/// rank 0, advances the global `sys` by `steps` over all ranks of `comm` (the others are in
/// [`follow`]) and gathers the result back into `sys`. Each call sends the whole state to
/// every rank (in the checkpoint format, so the result is the serial run's): meant for many
/// steps between two samples. Collective.
pub fn lead_advance<C: Comm>(
    sys: &mut System,
    steps: u64,
    comm: &C,
    dims: Option<[usize; 3]>,
) -> Result<()> {
    let bytes = sys.checkpoint_bytes();
    let mut w = Vec::with_capacity(bytes.len() / 8 + 4);
    w.extend([ADVANCE, steps, bytes.len() as u64]);
    w.extend(bytes.chunks(8).map(|c| {
        let mut b = [0u8; 8];
        b[..c.len()].copy_from_slice(c);
        u64::from_le_bytes(b)
    }));
    comm.broadcast(w);
    let mut d = Decomposed::new(sys.clone(), comm, dims)?;
    d.run(steps)?;
    *sys = d.gather().expect("rank 0 gathers");
    Ok(())
}

/// On rank 0: ends the [`follow`] loops of the other ranks. Collective.
pub fn stop_followers<C: Comm>(comm: &C) {
    comm.broadcast(vec![STOP]);
}

/// On ranks other than 0: takes part in every [`lead_advance`] of rank 0 until
/// [`stop_followers`]. Errors are reported by rank 0 (every rank meets them at the same
/// step), so this rank just waits for the next command. Collective.
pub fn follow<C: Comm>(comm: &C, dims: Option<[usize; 3]>) {
    loop {
        let w = comm.broadcast(Vec::new());
        if w.first() != Some(&ADVANCE) {
            return;
        }
        let (steps, len) = (w[1], w[2] as usize);
        let bytes: Vec<u8> = w[3..]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .take(len)
            .collect();
        let Ok(sys) = System::from_checkpoint_bytes(&bytes, Path::new("(rank 0's state)")) else {
            continue;
        };
        if let Ok(mut d) = Decomposed::new(sys, comm, dims)
            && d.run(steps).is_ok()
        {
            d.gather();
        }
    }
}

/// The history of pair `q` if it is not blank (a blank history is the state of every pair
/// out of contact).
fn history(l: &PairList, q: usize, plastic: bool) -> Option<(V3, PlasticMemory)> {
    let s = l.spring[q];
    let m = if plastic {
        l.plastic[q]
    } else {
        PlasticMemory::default()
    };
    (s != V3::zeros() || m != PlasticMemory::default()).then_some((s, m))
}

/// Sphere `k` of `sys` as a record with global id `gid`.
fn part_of<N, R>(sys: &System<N, R>, k: usize, gid: u64, owned: bool) -> Part {
    let p = &sys.p;
    let np = sys.planes.len();
    Part {
        gid,
        owned,
        position: p.position[k],
        velocity: p.velocity[k],
        omega: p.angular_velocity[k],
        force: p.force[k],
        torque: p.torque[k],
        radius: p.radius[k],
        mass: p.mass[k],
        inertia: p.inertia[k],
        icm: p.inv_contact_mass[k],
        material: p.material[k],
        species: p.species[k],
        kind: p.kind[k],
        reference_position: p.reference_position[k],
        image: p.image[k],
        ref_pos: sys.ref_pos[k],
        plane_spring: sys.plane_spring[k * np..(k + 1) * np].to_vec(),
        plane_plastic: if sys.plane_plastic.is_empty() {
            Vec::new()
        } else {
            sys.plane_plastic[k * np..(k + 1) * np].to_vec()
        },
        mesh: sys.mesh_contacts[k].clone(),
    }
}

/// The spheres and pair histories of the messages `got` (`[count, spheres.., count, pairs..]`
/// each).
fn decode(got: &[Vec<u64>], np: usize, plastic: bool) -> (Vec<Part>, PairMap) {
    let mut parts = Vec::new();
    let mut pairs = PairMap::new();
    for words in got {
        if words.is_empty() {
            continue;
        }
        let mut d = Dec::new(words);
        let n = d.u();
        for _ in 0..n {
            parts.push(d.part(np, plastic));
        }
        let n = d.u();
        for _ in 0..n {
            let (a, b, s, m) = d.pair(plastic);
            pairs.insert((a, b), (s, m));
        }
        debug_assert!(d.done());
    }
    (parts, pairs)
}

/// Replaces the spheres of `sys` by `parts` (in global-id order), builds the neighbour list
/// at their positions of the last build (the list the serial run holds) with `n_builds`
/// builds counted, and sets the histories of `pairs`: for every pair with an owned sphere
/// (`id_table`: `None`: a rank's local system, ids `0..n`; `Some(len)`: the global system,
/// ids the global ids, every pair). Returns the global ids and the owned flags.
fn assemble<N: NormalForce, R: RollingResistance>(
    sys: &mut System<N, R>,
    mut parts: Vec<Part>,
    pairs: &PairMap,
    n_builds: u64,
    id_table: Option<usize>,
) -> (Vec<u64>, Vec<bool>) {
    parts.sort_unstable_by_key(|q| q.gid);
    let n = parts.len();
    let plastic = sys.law.normal.keeps_memory();
    let mut p = Particles::default();
    let mut plane_spring = Vec::new();
    let mut plane_plastic = Vec::new();
    let mut mesh_contacts = Vec::with_capacity(n);
    for (k, q) in parts.iter_mut().enumerate() {
        p.id.push(if id_table.is_some() { q.gid } else { k as u64 });
        p.position.push(q.ref_pos);
        p.velocity.push(q.velocity);
        p.angular_velocity.push(q.omega);
        p.force.push(q.force);
        p.torque.push(q.torque);
        p.radius.push(q.radius);
        p.mass.push(q.mass);
        p.inertia.push(q.inertia);
        p.inv_contact_mass.push(q.icm);
        p.material.push(q.material);
        p.species.push(q.species);
        p.kind.push(q.kind);
        p.reference_position.push(q.reference_position);
        p.image.push(q.image);
        plane_spring.extend_from_slice(&q.plane_spring);
        if plastic {
            plane_plastic.extend_from_slice(&q.plane_plastic);
        }
        mesh_contacts.push(std::mem::take(&mut q.mesh));
    }
    sys.index_of_id = match id_table {
        None => (0..n as u32).collect(),
        Some(len) => {
            let mut t = vec![REMOVED_ID; len];
            for (k, q) in parts.iter().enumerate() {
                t[q.gid as usize] = k as u32;
            }
            t
        }
    };
    sys.p = p;
    sys.n_free = sys.p.free_count();
    sys.plane_spring = plane_spring;
    sys.plane_plastic = plane_plastic;
    sys.mesh_contacts = mesh_contacts;
    sys.work_mask = if id_table.is_some() {
        Vec::new()
    } else {
        parts.iter().map(|q| q.owned).collect()
    };
    sys.list = PairList::default();
    sys.partition = Partition::default();
    sys.cross_buf.clear();
    sys.block_work.clear();
    sys.grid = Grid::new(&sys.sbox, &sys.p.radius, sys.params.skin);
    if n > 0 {
        // the list of the last build, at its positions (rebuild counts itself)
        sys.n_builds = n_builds - 1;
        sys.rebuild();
    } else {
        sys.ref_pos.clear();
    }
    sys.n_builds = n_builds;
    for (k, q) in parts.iter().enumerate() {
        sys.p.position[k] = q.position;
    }
    let gid: Vec<u64> = parts.iter().map(|q| q.gid).collect();
    let owned: Vec<bool> = parts.iter().map(|q| q.owned).collect();
    let all = id_table.is_some();
    let l = &mut sys.list;
    for q in 0..l.len() {
        let (i, j) = (l.i[q] as usize, l.j[q] as usize);
        if !(all || owned[i] || owned[j]) {
            continue;
        }
        if let Some(&(s, m)) = pairs.get(&(gid[i], gid[j])) {
            l.spring[q] = s;
            if plastic {
                l.plastic[q] = m;
            }
        }
    }
    (gid, owned)
}
