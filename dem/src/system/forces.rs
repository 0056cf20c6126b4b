//! The force passes of a step: the pair context (one immutable value per overlapping pair,
//! handed to the contact kernel), the sphere-sphere and sphere-plane contacts, gravity and
//! the second half kick of velocity Verlet.

use crate::contact::{
    self, ContactForce, ContactGeometry, ContactHistory, ContactLaw, NormalForce, PlasticMemory,
    RollingResistance,
};
use crate::detection::verlet::BLOCK;
use crate::integrate;
use crate::material::{MaterialId, MaterialTable, PairMaterial};
use crate::mesh::MeshWall;
use crate::mesh::contact::{self as mesh_contact, MeshContact, Scratch};
use crate::mesh::geometry::Touch;
use crate::particles::ParticleKind;
use crate::walls::{MotionAt, Plane};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// What the per-range passes report (all order-independent: minima).
#[derive(Debug, Clone, Copy)]
pub(super) struct Report {
    /// First neighbour-list pair over the overlap guard, `u64::MAX` if none.
    pub bad_pair: u64,
    /// First particle over the overlap guard against a plane.
    pub bad_plane: u64,
    /// First particle over the overlap guard against a mesh.
    pub bad_mesh: u64,
    /// First particle with a non-finite force or velocity.
    pub non_finite: u64,
}

impl Report {
    pub const NONE: Report = Report {
        bad_pair: u64::MAX,
        bad_plane: u64::MAX,
        bad_mesh: u64::MAX,
        non_finite: u64::MAX,
    };
    pub fn any(&self) -> bool {
        self.bad_pair != u64::MAX
            || self.bad_plane != u64::MAX
            || self.bad_mesh != u64::MAX
            || self.non_finite != u64::MAX
    }
    pub fn merge(a: Report, b: Report) -> Report {
        Report {
            bad_pair: a.bad_pair.min(b.bad_pair),
            bad_plane: a.bad_plane.min(b.bad_plane),
            bad_mesh: a.bad_mesh.min(b.bad_mesh),
            non_finite: a.non_finite.min(b.non_finite),
        }
    }
}

/// Read-only data of the force passes that is fixed for a whole segment of steps.
pub(super) struct Fixed<'a, N, R> {
    pub radius: &'a [f64],
    pub icm: &'a [f64],
    pub mat: &'a [MaterialId],
    pub kind: &'a [ParticleKind],
    pub mass: &'a [f64],
    pub inertia: &'a [f64],
    pub li: &'a [u32],
    pub lj: &'a [u32],
    pub lshift: &'a [u8],
    pub row_start: &'a [u32],
    pub shifts: &'a [V3; 27],
    pub materials: &'a MaterialTable,
    pub law: &'a ContactLaw<N, R>,
    pub gravity: V3,
    pub dt: f64,
    /// Time increment of the tangential springs (0 at set-up).
    pub hist_dt: f64,
    pub overlap_limit: f64,
    /// Whether the normal model keeps per-contact memory.
    pub plastic: bool,
    /// The triangle-mesh walls.
    pub meshes: &'a [MeshWall],
    /// Per particle: whether its wall work counts (empty: all; a rank of a decomposed run
    /// counts only the spheres it owns, not its ghosts).
    pub counts_work: &'a [bool],
}

impl<N, R> Fixed<'_, N, R> {
    /// Whether the wall work on particle `i` counts here.
    #[inline(always)]
    fn counts_work(&self, i: usize) -> bool {
        self.counts_work.is_empty() || self.counts_work[i]
    }
}

/// Read-only data of one force pass: the segment's fixed data, the positions and the plane
/// states (plane, point, velocity) of this step.
pub(super) struct Ctx<'a, N, R> {
    pub pos: &'a [V3],
    pub plane_state: &'a [(Plane, V3, MotionAt)],
    /// The meshes' motions at this step's time, one per mesh.
    pub mesh_state: &'a [MotionAt],
    pub fixed: &'a Fixed<'a, N, R>,
}

impl<'a, N, R> std::ops::Deref for Ctx<'a, N, R> {
    type Target = Fixed<'a, N, R>;
    fn deref(&self) -> &Fixed<'a, N, R> {
        self.fixed
    }
}

/// One body of a pair as the pair loop read it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Body {
    /// Radius [m].
    pub radius: f64,
    /// Velocity [m/s].
    pub velocity: V3,
    /// Angular velocity [rad/s].
    pub spin: V3,
}

/// One overlapping pair as the pair loop found it: the immutable input of the contact kernel
/// ([`Ctx::contact`]), built once per pair.
#[derive(Debug, Clone, Copy)]
pub(super) struct PairContext<'m> {
    /// The pair's index in the neighbour list (names it in the overlap guard).
    pub index: usize,
    /// Centre separation `x_i - x_j` (periodic image applied) [m].
    pub d: V3,
    /// `|d|^2` [m^2], already known to be below `(R_i + R_j)^2`.
    pub d2: f64,
    /// Body i.
    pub i: Body,
    /// Body j.
    pub j: Body,
    /// Effective mass `m*` [kg].
    pub m_eff: f64,
    /// Mixed material parameters of the pair.
    pub material: &'m PairMaterial,
}

impl<N: NormalForce, R: RollingResistance> Ctx<'_, N, R> {
    /// Evaluates list pair `q` = (i, j) with the velocities `vel`, `omega`; `None` when not
    /// in contact (history reset).
    #[inline(always)]
    pub fn pair(
        &self,
        q: usize,
        vel: &[V3],
        omega: &[V3],
        history: ContactHistory<'_>,
        bad: &mut u64,
    ) -> Option<ContactForce> {
        let (i, j) = (self.li[q] as usize, self.lj[q] as usize);
        let d = self.pos[i] - self.pos[j] - self.shifts[self.lshift[q] as usize];
        let (ri, rj) = (self.radius[i], self.radius[j]);
        let rs = ri + rj;
        let d2 = d.norm_squared();
        if d2 >= rs * rs {
            reset(history);
            return None;
        }
        let pc = PairContext {
            index: q,
            d,
            d2,
            i: Body {
                radius: ri,
                velocity: vel[i],
                spin: omega[i],
            },
            j: Body {
                radius: rj,
                velocity: vel[j],
                spin: omega[j],
            },
            m_eff: 1.0 / (self.icm[i] + self.icm[j]),
            material: self.materials.pair(self.mat[i], self.mat[j]),
        };
        Some(self.contact(&pc, history, bad))
    }

    /// The contact kernel on a pair known to overlap: geometry once, the overlap guard (the
    /// first offending pair goes to `bad`), then the contact law.
    #[inline(always)]
    pub fn contact(
        &self,
        pc: &PairContext<'_>,
        history: ContactHistory<'_>,
        bad: &mut u64,
    ) -> ContactForce {
        let dist = pc.d2.sqrt();
        let g = ContactGeometry::new(
            pc.d,
            dist,
            pc.i.radius,
            pc.j.radius,
            pc.m_eff,
            pc.i.velocity,
            pc.j.velocity,
            pc.i.spin,
            pc.j.spin,
        );
        if g.overlap > self.overlap_limit * pc.i.radius.min(pc.j.radius) && (pc.index as u64) < *bad
        {
            *bad = pc.index as u64;
        }
        contact::evaluate(self.law, pc.material, &g, history, self.hist_dt)
    }
}

/// Clears the history of a pair that is not in contact (writes only if needed).
#[inline(always)]
fn reset(history: ContactHistory<'_>) {
    let spring = history.spring;
    if spring.x != 0.0 || spring.y != 0.0 || spring.z != 0.0 {
        *spring = V3::zeros();
    }
    if let Some(m) = history.plastic
        && m.f_max != 0.0
    {
        *m = PlasticMemory::default();
    }
}

/// Mutable per-range data of pass B.
pub(super) struct RangeMut<'a> {
    pub start: usize,
    pub end: usize,
    /// Index of the range's first pair in the list.
    pub pair0: usize,
    pub force: &'a mut [V3],
    pub torque: &'a mut [V3],
    pub vel: &'a mut [V3],
    pub omega: &'a mut [V3],
    pub spring: &'a mut [V3],
    pub plastic: &'a mut [PlasticMemory],
    pub plane_spring: &'a mut [V3],
    pub plane_plastic: &'a mut [PlasticMemory],
    /// Mesh contacts of the range's particles.
    pub mesh_contacts: &'a mut [Vec<MeshContact>],
    pub work: &'a mut [f64],
    /// The range's cross pairs (list indices) and the index of the first one's buffer slot.
    pub cross: &'a [u32],
    pub cross0: usize,
    /// (particle, buffer slot) of the cross pairs of earlier ranges that end in this range.
    pub incoming: &'a [(u32, u32)],
}

/// Pass B on one range: incoming cross pairs, own pairs in list order, planes, gravity, kick.
pub(super) fn pass_b<N: NormalForce, R: RollingResistance>(
    ctx: &Ctx<'_, N, R>,
    rg: &mut RangeMut<'_>,
    buf: &[Option<ContactForce>],
    kick: bool,
    np: usize,
) -> Report {
    let s = rg.start;
    let mut rep = Report::NONE;
    rg.force.iter_mut().for_each(|f| *f = V3::zeros());
    rg.torque.iter_mut().for_each(|t| *t = V3::zeros());
    for &(k, slot) in rg.incoming {
        if let Some(cf) = &buf[slot as usize] {
            let l = k as usize - s;
            rg.force[l] -= cf.force;
            rg.torque[l] += cf.torque_j;
        }
    }
    let mut cursor = 0usize;
    let half = 0.5 * ctx.dt;
    let mut ms = MeshScratch::default();
    let end = rg.end;
    for i in s..end {
        let li = i - s;
        let vi = rg.vel[li];
        let wi = rg.omega[li];
        let xi = ctx.pos[i];
        let ri = ctx.radius[i];
        let icm_i = ctx.icm[i];
        let mat_i = ctx.mat[i];
        // contributions of earlier rows and incoming pairs are already in force[li]; adding
        // the own row in list order keeps the serial summation order
        let mut fi = rg.force[li];
        let mut ti = rg.torque[li];
        let p0 = ctx.row_start[i] as usize;
        let p1 = ctx.row_start[i + 1] as usize;
        let js = &ctx.lj[p0..p1];
        let shs = &ctx.lshift[p0..p1];
        let springs = &mut rg.spring[p0 - rg.pair0..p1 - rg.pair0];
        for (k, ((&ju, &sh), spring)) in js.iter().zip(shs).zip(springs.iter_mut()).enumerate() {
            let j = ju as usize;
            let q = p0 + k;
            if j < end {
                let d = xi - ctx.pos[j] - ctx.shifts[sh as usize];
                let rj = ctx.radius[j];
                let rs = ri + rj;
                let d2 = d.norm_squared();
                let history = ContactHistory {
                    spring,
                    plastic: if ctx.plastic {
                        Some(&mut rg.plastic[q - rg.pair0])
                    } else {
                        None
                    },
                };
                if d2 >= rs * rs {
                    reset(history);
                    continue;
                }
                let lj = j - s;
                let pc = PairContext {
                    index: q,
                    d,
                    d2,
                    i: Body {
                        radius: ri,
                        velocity: vi,
                        spin: wi,
                    },
                    j: Body {
                        radius: rj,
                        velocity: rg.vel[lj],
                        spin: rg.omega[lj],
                    },
                    m_eff: 1.0 / (icm_i + ctx.icm[j]),
                    material: ctx.materials.pair(mat_i, ctx.mat[j]),
                };
                let cf = ctx.contact(&pc, history, &mut rep.bad_pair);
                fi += cf.force;
                ti += cf.torque_i;
                rg.force[lj] -= cf.force;
                rg.torque[lj] += cf.torque_j;
            } else {
                debug_assert_eq!(rg.cross[cursor] as usize, q);
                if let Some(cf) = &buf[rg.cross0 + cursor] {
                    fi += cf.force;
                    ti += cf.torque_i;
                }
                cursor += 1;
            }
        }
        rg.force[li] = fi;
        rg.torque[li] = ti;
        // particle i is complete apart from planes and gravity
        let free = matches!(ctx.kind[i], ParticleKind::Free);
        if free {
            for (ip, (pl, pt, motion)) in ctx.plane_state.iter().enumerate() {
                let h = (ctx.pos[i] - pt).dot(&pl.normal);
                let hidx = li * np + ip;
                let ri = ctx.radius[i];
                if h >= ri {
                    rg.plane_spring[hidx] = V3::zeros();
                    if ctx.plastic {
                        rg.plane_plastic[hidx] = PlasticMemory::default();
                    }
                    continue;
                }
                let m = 1.0 / ctx.icm[i];
                // the wall's velocity at the foot of the sphere on the plane (a translation:
                // the same everywhere; a plate turning about its normal: omega x (c - origin))
                let pv = motion.velocity(ctx.pos[i] - h * pl.normal);
                let g = ContactGeometry::sphere_plane(pl.normal, h, ri, m, vi, wi, pv);
                if g.overlap > ctx.overlap_limit * ri && (i as u64) < rep.bad_plane {
                    rep.bad_plane = i as u64;
                }
                let pm = ctx.materials.pair(ctx.mat[i], pl.material);
                let history = ContactHistory {
                    spring: &mut rg.plane_spring[hidx],
                    plastic: if ctx.plastic {
                        Some(&mut rg.plane_plastic[hidx])
                    } else {
                        None
                    },
                };
                let cf = contact::evaluate(ctx.law, pm, &g, history, ctx.hist_dt);
                rg.force[li] += cf.force;
                rg.torque[li] += cf.torque_i;
                // power delivered by a moving plane
                if ctx.counts_work(i) {
                    rg.work[i / BLOCK - s / BLOCK] += cf.force.dot(&pv);
                }
            }
            if !ctx.meshes.is_empty() {
                mesh_pass(ctx, rg, i, &mut ms, &mut rep);
            }
            rg.force[li] += ctx.gravity * ctx.mass[i];
            if kick {
                integrate::half_kick(
                    &mut rg.vel[li],
                    &mut rg.omega[li],
                    &rg.force[li],
                    &rg.torque[li],
                    ctx.mass[i],
                    ctx.inertia[i],
                    half,
                );
            }
            let ok = rg.force[li]
                .iter()
                .chain(rg.vel[li].iter())
                .all(|c| c.is_finite());
            if !ok && (i as u64) < rep.non_finite {
                rep.non_finite = i as u64;
            }
        } else {
            // power delivered by a moving wall particle: minus (force on it) . (its velocity)
            if ctx.counts_work(i) {
                rg.work[i / BLOCK - s / BLOCK] -= rg.force[li].dot(&rg.vel[li]);
            }
        }
    }
    rep
}

/// Scratch space of the mesh contacts of one range.
#[derive(Default)]
struct MeshScratch {
    search: Scratch,
    touches: Vec<Touch>,
    next: Vec<MeshContact>,
    used: Vec<bool>,
}

/// The mesh contacts of free particle `i` (in range `rg`): search in each mesh's reference
/// frame at this step's time, carry the histories, evaluate the contact law as for a plane (R* = R,
/// m* = m) with the wall velocity at the contact point, and add the wall's power.
fn mesh_pass<N: NormalForce, R: RollingResistance>(
    ctx: &Ctx<'_, N, R>,
    rg: &mut RangeMut<'_>,
    i: usize,
    ms: &mut MeshScratch,
    rep: &mut Report,
) {
    let li = i - rg.start;
    let (x, r) = (ctx.pos[i], ctx.radius[i]);
    let (v, w) = (rg.vel[li], rg.omega[li]);
    let old = &rg.mesh_contacts[li];
    ms.touches.clear();
    ms.next.clear();
    ms.used.clear();
    ms.used.resize(old.len(), false);
    for (im, mw) in ctx.meshes.iter().enumerate() {
        let xr = ctx.mesh_state[im].reference_position(x);
        let first = ms.touches.len();
        mesh_contact::find(&mw.mesh, xr, r, &mut ms.search, &mut ms.touches);
        mesh_contact::carry(
            im as u32,
            &mw.mesh,
            &ms.touches[first..],
            old,
            &mut ms.used,
            &mut ms.next,
        );
    }
    let m = 1.0 / ctx.icm[i];
    for (c, t) in ms.next.iter_mut().zip(&ms.touches) {
        let mw = &ctx.meshes[c.mesh as usize];
        let motion = &ctx.mesh_state[c.mesh as usize];
        let n = motion.rotate(t.normal);
        let p = motion.position(t.point);
        let v_wall = motion.velocity(p);
        let mut g = ContactGeometry::sphere_plane(n, t.dist, r, m, v, w, v_wall);
        g.relative_spin = w - motion.angular_velocity();
        c.overlap = g.overlap;
        if g.overlap > ctx.overlap_limit * r && (i as u64) < rep.bad_mesh {
            rep.bad_mesh = i as u64;
        }
        let pm = ctx.materials.pair(ctx.mat[i], mw.material);
        let history = ContactHistory {
            spring: &mut c.spring,
            plastic: if ctx.plastic {
                Some(&mut c.plastic)
            } else {
                None
            },
        };
        let cf = contact::evaluate(ctx.law, pm, &g, history, ctx.hist_dt);
        rg.force[li] += cf.force;
        rg.torque[li] += cf.torque_i;
        // power delivered by the moving mesh at the contact point
        if ctx.counts_work(i) {
            rg.work[i / BLOCK - rg.start / BLOCK] += cf.force.dot(&v_wall);
        }
    }
    let slot = &mut rg.mesh_contacts[li];
    slot.clear();
    slot.extend_from_slice(&ms.next);
}
