//! Triangle-mesh walls: a sphere on a triangulated incline against the same analytic plane
//! (frictionless sliding and rolling trajectories, 5/7 g sin(theta)), a sphere sliding over
//! edges and vertices of a flat mesh at rest (one contact, the static overlap of m g), a
//! vibrating mesh against the same vibrating plane, a turntable (the wall velocity at the
//! contact point: a rolling sphere orbits at 2/7 of the disc's rate), the STL reader, thread
//! count determinism and checkpoint restart with meshes.

use dem::mesh::{MeshWall, TriMesh};
use dem::{ContactLaw, DemError, Material, Motion, Plane, SimBox, Sphere, System, SystemBuilder};
use nalgebra::Vector3;
use std::path::Path;

type V3 = Vector3<f64>;

const R: f64 = 1e-3;
const G: f64 = 9.81;
const E: f64 = 5e6;
const NU: f64 = 0.3;
const RHO: f64 = 2500.0;

fn material(mu: f64) -> Material {
    Material::new(E, NU, RHO)
        .with_restitution(0.5)
        .with_friction(mu)
}

fn mass() -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

/// Hertz static overlap under the normal load `f`.
fn static_overlap(f: f64) -> f64 {
    let e_star = E / (2.0 * (1.0 - NU * NU));
    (f / (4.0 / 3.0 * e_star * R.sqrt())).powf(2.0 / 3.0)
}

/// A square patch `u, w in [-half, half]` of the plane spanned by the unit vectors `u`,
/// `w` through `origin`, split into `n x n` squares of two triangles each (diagonal
/// alternating), oriented so that the normal is `u x w`.
fn patch(origin: V3, u: V3, w: V3, half: f64, n: usize) -> TriMesh {
    let mut vertices = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let a = -half + 2.0 * half * i as f64 / n as f64;
            let b = -half + 2.0 * half * j as f64 / n as f64;
            vertices.push(origin + u * a + w * b);
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (p00, p10, p01, p11) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            if (i + j) % 2 == 0 {
                tris.push([p00, p10, p11]);
                tris.push([p00, p11, p01]);
            } else {
                tris.push([p00, p10, p01]);
                tris.push([p10, p11, p01]);
            }
        }
    }
    TriMesh::new(vertices, tris).unwrap()
}

/// The incline: tilted by `theta` about y, down-slope direction `u`, normal `n = u x y`.
fn incline(theta: f64) -> (V3, V3, V3) {
    let u = V3::new(theta.cos(), 0.0, -theta.sin());
    let w = V3::new(0.0, 1.0, 0.0);
    (u, w, u.cross(&w))
}

/// One sphere starting at rest on the incline at in-plane position (`a`, `b`), on the plane
/// wall or on the 12 x 12 x 2 triangle mesh of the same plane; returns (time, position,
/// velocity) every 100 steps over `steps` steps.
fn on_incline(mu: f64, mesh: bool, a: f64, b: f64, steps: usize) -> Vec<(f64, V3, V3)> {
    let theta = 20f64.to_radians();
    let (u, w, n) = incline(theta);
    let mut bld = SystemBuilder::new(SimBox::new([-0.05; 3], [0.05; 3], [false; 3]));
    let m = bld.material(material(mu)).unwrap();
    bld.contact_law(ContactLaw::hertz_restitution())
        .gravity([0.0, 0.0, -G])
        .time_step(1e-5);
    if mesh {
        // 2 mm squares: the sphere crosses edges, diagonals and vertices
        bld.add_mesh(MeshWall::new(patch(V3::zeros(), u, w, 12e-3, 12), m));
    } else {
        bld.add_plane(Plane {
            point: V3::zeros(),
            normal: n,
            material: m,
            motion: Motion::Fixed,
        });
    }
    let alpha = static_overlap(mass() * G * theta.cos());
    let x0 = u * a + w * b + n * (R - alpha);
    bld.add_sphere(Sphere::new(x0.into(), R, m));
    let mut sys = bld.build().unwrap();
    let mut out = Vec::new();
    for _ in 0..steps / 100 {
        sys.run(100, &mut []).unwrap();
        let p = sys.particles();
        out.push((sys.time(), p.position[0], p.velocity[0]));
        if mesh {
            assert!(
                sys.mesh_contacts(0).len() == 1,
                "t = {}: {} mesh contacts",
                sys.time(),
                sys.mesh_contacts(0).len()
            );
        }
    }
    out
}

fn max_diff(a: &[(f64, V3, V3)], b: &[(f64, V3, V3)]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(dx, dv), (p, q)| {
        (dx.max((p.1 - q.1).norm()), dv.max((p.2 - q.2).norm()))
    })
}

#[test]
fn sphere_on_inclined_mesh_matches_the_plane() {
    let theta = 20f64.to_radians();
    let (u, _, _) = incline(theta);
    // paths: along a mesh line (through a vertex every 2 mm), and across the cells
    for (a, b) in [(-10e-3, 0.0), (-10e-3, -1.3e-3)] {
        for (mu, expect, label) in [
            (0.0, G * theta.sin(), "frictionless sliding"),
            (0.5, 5.0 / 7.0 * G * theta.sin(), "rolling"),
        ] {
            let steps = 10_000;
            let plane = on_incline(mu, false, a, b, steps);
            let mesh = on_incline(mu, true, a, b, steps);
            let (dx, dv) = max_diff(&plane, &mesh);
            let (t, x, _) = *mesh.last().unwrap();
            let s = (x - plane[0].1).dot(&u);
            let x_start = (x - plane.last().unwrap().1).norm();
            eprintln!(
                "{label}, path ({a}, {b}): mesh vs plane max |dx| = {dx:.3e} m, max |dv| = {dv:.3e} m/s over {s:.4} m; final dx {x_start:.3e}"
            );
            // the down-slope acceleration from the distance run since the first sample
            let (t0, x0, v0) = mesh[0];
            let acc = 2.0 * ((x - x0).dot(&u) - v0.dot(&u) * (t - t0)) / (t - t0).powi(2);
            assert!(
                (acc - expect).abs() / expect < 2e-3,
                "{label}: acceleration {acc} vs {expect}"
            );
            assert!(s > 8e-3, "{label}: the sphere ran {s} m only");
            assert!(
                dx < 1e-12 && dv < 1e-10,
                "{label}: mesh and plane trajectories differ by {dx:e} m, {dv:e} m/s"
            );
        }
    }
}

/// A frictionless sphere pushed across a horizontal mesh at its static overlap: one contact
/// at every step, the height stays at the equilibrium one (no kick at edges or vertices) and
/// the normal force is m g.
#[test]
fn sphere_sliding_over_edges_and_vertices_feels_one_contact() {
    let mut bld = SystemBuilder::new(SimBox::new([-0.05; 3], [0.05; 3], [false; 3]));
    let m = bld.material(material(0.0)).unwrap();
    bld.contact_law(ContactLaw::hertz_restitution())
        .gravity([0.0, 0.0, -G])
        .time_step(1e-5);
    let x = V3::new(1.0, 0.0, 0.0);
    let y = V3::new(0.0, 1.0, 0.0);
    bld.add_mesh(MeshWall::new(patch(V3::zeros(), x, y, 8e-3, 8), m));
    let alpha = static_overlap(mass() * G);
    let z_eq = R - alpha;
    // along a mesh line through the vertices, and along the diagonals of the squares
    bld.add_sphere(Sphere::new([-6e-3, 0.0, z_eq], R, m).with_velocity([1.0, 0.0, 0.0]));
    bld.add_sphere(Sphere::new([-6e-3, -6e-3, z_eq], R, m).with_velocity([0.7, 0.7, 0.0]));
    let mut sys = bld.build().unwrap();
    let mut dz: f64 = 0.0;
    for _ in 0..1200 {
        sys.step().unwrap();
        for id in 0..2 {
            let k = sys.index_of(id);
            let cs = sys.mesh_contacts(k);
            assert_eq!(
                cs.len(),
                1,
                "t = {}: sphere {id} has {} contacts",
                sys.time(),
                cs.len()
            );
            let f = 4.0 / 3.0 * E / (2.0 * (1.0 - NU * NU)) * R.sqrt() * cs[0].overlap.powf(1.5);
            assert!(
                (f - mass() * G).abs() < 1e-9 * mass() * G,
                "normal force {f} vs m g {}",
                mass() * G
            );
            dz = dz.max((sys.particles().position[k].z - z_eq).abs());
        }
    }
    let xs = sys.particles().position[sys.index_of(0)].x;
    eprintln!("max |z - z_eq| = {dz:.3e} m; sphere 0 ran to x = {xs:.4}");
    assert!(xs > 5e-3, "the sphere must cross the mesh");
    assert!(dz < 1e-12, "height deviates by {dz} m");
}

/// Vibrating wall along (0.6, 0, 0.8) at 20 Hz, 0.5 mm: a mesh and a plane carry a rough
/// sphere the same way, and deliver the same work.
#[test]
fn vibrating_mesh_matches_vibrating_plane() {
    let run = |mesh: bool| {
        let mut bld = SystemBuilder::new(SimBox::new([-0.05; 3], [0.05; 3], [false; 3]));
        let m = bld.material(material(0.5)).unwrap();
        bld.contact_law(ContactLaw::hertz_restitution())
            .gravity([0.0, 0.0, -G])
            .time_step(1e-5);
        let motion = Motion::Sinusoidal {
            direction: V3::new(0.6, 0.0, 0.8),
            amplitude: 5e-4,
            frequency: 20.0,
            phase: 0.3,
        };
        if mesh {
            let (x, y) = (V3::new(1.0, 0.0, 0.0), V3::new(0.0, 1.0, 0.0));
            bld.add_mesh(MeshWall::new(patch(V3::zeros(), x, y, 8e-3, 8), m).with_motion(motion));
        } else {
            bld.add_plane(Plane {
                point: V3::zeros(),
                normal: V3::new(0.0, 0.0, 1.0),
                material: m,
                motion,
            });
        }
        bld.add_sphere(Sphere::new([-1e-3, 0.3e-3, 1.5e-3], R, m));
        let mut sys = bld.build().unwrap();
        let mut out = Vec::new();
        for _ in 0..100 {
            sys.run(100, &mut []).unwrap();
            let p = sys.particles();
            out.push((sys.time(), p.position[0], p.velocity[0]));
        }
        (out, sys.energy().wall_work)
    };
    let (plane, w_plane) = run(false);
    let (mesh, w_mesh) = run(true);
    let (dx, dv) = max_diff(&plane, &mesh);
    eprintln!(
        "vibrating: max |dx| = {dx:.3e} m, |dv| = {dv:.3e} m/s; wall work {w_mesh:.6e} vs {w_plane:.6e} J"
    );
    let travel = (mesh.last().unwrap().1 - mesh[0].1).norm();
    assert!(travel > 1e-4, "the wall must move the sphere ({travel} m)");
    assert!(w_plane.abs() > 0.0);
    assert!(dx < 1e-12 && dv < 1e-9, "dx {dx:e}, dv {dv:e}");
    assert!((w_mesh - w_plane).abs() < 1e-9 * w_plane.abs());
}

/// A sphere on a turntable (a triangle-fan disc rotating at W about z): once it rolls, its
/// contact point moves with the disc, and its velocity turns at 2/7 W (the classic result
/// for a ball on a turntable). Both need the wall velocity at the contact point.
#[test]
fn sphere_on_a_turntable_orbits_at_two_sevenths() {
    let w_disc = 10.0;
    let mut bld = SystemBuilder::new(SimBox::new([-0.05; 3], [0.05; 3], [false; 3]));
    let m = bld.material(material(0.5)).unwrap();
    bld.contact_law(ContactLaw::hertz_restitution())
        .gravity([0.0, 0.0, -G])
        .time_step(1e-5);
    let nseg = 24;
    let rd = 0.03;
    let mut vertices = vec![V3::zeros()];
    for k in 0..nseg {
        let a = 2.0 * std::f64::consts::PI * k as f64 / nseg as f64;
        vertices.push(V3::new(rd * a.cos(), rd * a.sin(), 0.0));
    }
    let tris = (0..nseg as u32)
        .map(|k| [0, 1 + k, 1 + (k + 1) % nseg as u32])
        .collect();
    let disc = TriMesh::new(vertices, tris).unwrap();
    bld.add_mesh(MeshWall::new(disc, m).with_motion(Motion::Rotation {
        origin: V3::zeros(),
        axis: V3::new(0.0, 0.0, 1.0),
        angular_speed: w_disc,
    }));
    let alpha = static_overlap(mass() * G);
    bld.add_sphere(Sphere::new([5e-3, 0.0, R - alpha], R, m));
    let mut sys = bld.build().unwrap();
    // slipping ends within a few ms; then sample the velocity direction
    sys.run(5_000, &mut []).unwrap();
    let slip = |sys: &System| {
        let p = sys.particles();
        let (x, v, w) = (p.position[0], p.velocity[0], p.angular_velocity[0]);
        let n = V3::new(0.0, 0.0, 1.0);
        let c = x - n * R;
        let v_c = v + w.cross(&(-n * R));
        let v_wall = V3::new(0.0, 0.0, w_disc).cross(&c);
        ((v_c - v_wall).norm(), v_wall.norm(), v)
    };
    let (s1, vw1, v1) = slip(&sys);
    let t1 = sys.time();
    sys.run(15_000, &mut []).unwrap();
    let (s2, vw2, v2) = slip(&sys);
    let t2 = sys.time();
    let angle = (v1.x * v2.y - v1.y * v2.x).atan2(v1.dot(&v2));
    let rate = angle / (t2 - t1);
    eprintln!(
        "turntable: slip {s1:.2e} / {vw1:.3e}, {s2:.2e} / {vw2:.3e} m/s; velocity turns at {rate:.5} rad/s (2/7 W = {:.5})",
        2.0 / 7.0 * w_disc
    );
    assert!(v1.norm() > 1e-3, "the disc must drag the sphere");
    assert!(
        s1 < 1e-3 * vw1 && s2 < 1e-3 * vw2,
        "the sphere must roll on the disc"
    );
    assert!(
        (rate - 2.0 / 7.0 * w_disc).abs() < 5e-3 * w_disc,
        "orbit rate {rate} vs 2/7 W"
    );
    // energy bookkeeping: the disc's work feeds the kinetic energy (dissipation >= 0)
    let e = sys.energy();
    assert!(
        e.wall_work > 0.0 && e.dissipated > -1e-3 * e.wall_work,
        "{e:?}"
    );
}

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn stl_ascii_and_binary_give_the_same_mesh_and_bad_files_are_named() {
    let a = TriMesh::read_stl(data("cube_ascii.stl")).unwrap();
    let b = TriMesh::read_stl(data("cube_binary.stl")).unwrap();
    assert_eq!(a.len(), 12);
    assert_eq!(a.vertices().len(), 8, "the cube's corners are welded");
    assert_eq!(a, b);
    // every edge of a closed cube is shared by two triangles
    let s = a.transformed(2.0, [1.0, 0.0, 0.0]).unwrap();
    assert!(s.vertices().iter().all(|v| v.x >= 1.0 && v.x <= 3.0));
    assert!(a.transformed(0.0, [0.0; 3]).is_err());

    let msg = |e: DemError| e.to_string();
    let e = msg(TriMesh::read_stl(data("bad_vertex.stl")).unwrap_err());
    assert!(
        e.contains("bad_vertex.stl") && e.contains("line 5") && e.contains("`zero`"),
        "{e}"
    );
    let e = msg(TriMesh::read_stl(data("degenerate.stl")).unwrap_err());
    assert!(
        e.contains("degenerate.stl") && e.contains("line 9") && e.contains("zero area"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    // binary: a truncated file, and a degenerate facet named by its index
    let bytes = std::fs::read(data("cube_binary.stl")).unwrap();
    let p = dir.path().join("cut.stl");
    std::fs::write(&p, &bytes[..bytes.len() - 10]).unwrap();
    let e = msg(TriMesh::read_stl(&p).unwrap_err());
    assert!(
        e.contains("cut.stl") && e.contains("needs 684 bytes"),
        "{e}"
    );
    let mut deg = bytes.clone();
    // facet 3: its third vertex onto its first
    let f3 = 84 + 50 * 3;
    let first: Vec<u8> = deg[f3 + 12..f3 + 24].to_vec();
    deg[f3 + 36..f3 + 48].copy_from_slice(&first);
    let p = dir.path().join("deg.stl");
    std::fs::write(&p, &deg).unwrap();
    let e = msg(TriMesh::read_stl(&p).unwrap_err());
    assert!(
        e.contains("deg.stl") && e.contains("facet 3") && e.contains("zero area"),
        "{e}"
    );
    // a huge facet count is refused from the header, before any allocation
    let mut huge = bytes[..84].to_vec();
    huge[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    let p = dir.path().join("huge.stl");
    std::fs::write(&p, &huge).unwrap();
    let e = msg(TriMesh::read_stl(&p).unwrap_err());
    assert!(
        e.contains("header") && e.contains("4294967295 facets"),
        "{e}"
    );
    let p = dir.path().join("open.stl");
    std::fs::write(&p, "solid x\n facet normal 0 0 1\n  outer loop\n").unwrap();
    let e = msg(TriMesh::read_stl(&p).unwrap_err());
    assert!(e.contains("line 3") && e.contains("ends inside"), "{e}");
    // builder validation names the mesh
    let mut bld = SystemBuilder::new(SimBox::new([-1.0; 3], [2.0; 3], [false; 3]));
    let m = bld.material(material(0.3)).unwrap();
    bld.add_mesh(MeshWall::new(a.clone(), m + 1));
    bld.add_sphere(Sphere::new([0.5, 0.5, 1.5], 0.1, m));
    let e = bld.build().unwrap_err().to_string();
    assert!(e.contains("mesh[0].material"), "{e}");
    let mut bld = SystemBuilder::new(SimBox::new([-1.0; 3], [2.0; 3], [false; 3]));
    let m = bld.material(material(0.3)).unwrap();
    bld.add_mesh(MeshWall::new(a, m).with_motion(Motion::Rotation {
        origin: V3::zeros(),
        axis: V3::new(0.0, 0.0, 2.0),
        angular_speed: 1.0,
    }));
    bld.add_sphere(Sphere::new([0.5, 0.5, 1.5], 0.1, m));
    let e = bld.build().unwrap_err().to_string();
    assert!(e.contains("mesh[0].motion.axis"), "{e}");
}

/// 600 spheres poured onto a bumpy mesh (random heights: convex and concave edges) inside a
/// rotating mesh cube... kept simple: a bumpy floor and a vibrating lid-less box.
fn pour(steps: u64) -> System {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let l = 0.02;
    let mut bld = SystemBuilder::new(SimBox::new(
        [0.0, 0.0, -0.01],
        [l, l, 0.05],
        [true, true, false],
    ));
    let m = bld
        .material(
            Material::new(5e6, 0.3, 2500.0)
                .with_yield_stress(5e4)
                .with_friction(0.4),
        )
        .unwrap();
    bld.contact_law(ContactLaw::plastic())
        .gravity([0.0, 0.0, -G])
        .time_step(5e-6)
        .reorder_interval(2)
        .parallel_grain(1);
    // bumpy floor: 10 x 10 squares over [-R, l + R]^2, heights up to 0.6 mm
    let n = 10;
    let h = (l + 2.0 * R) / n as f64;
    let mut vertices = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            vertices.push(V3::new(
                -R + i as f64 * h,
                -R + j as f64 * h,
                rng.random_range(0.0..6e-4),
            ));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    bld.add_mesh(
        MeshWall::new(TriMesh::new(vertices, tris).unwrap(), m).with_motion(Motion::Sinusoidal {
            direction: V3::new(0.0, 0.0, 1.0),
            amplitude: 2e-4,
            frequency: 30.0,
            phase: 0.0,
        }),
    );
    for k in 0..600 {
        let (i, j, z) = (k % 8, (k / 8) % 8, k / 64);
        bld.add_sphere(
            Sphere::new(
                [
                    1.2e-3 + i as f64 * 2.3e-3,
                    1.2e-3 + j as f64 * 2.3e-3,
                    2e-3 + z as f64 * 2.3e-3,
                ],
                R * (0.8 + 0.2 * ((k * 7) % 5) as f64 / 4.0),
                m,
            )
            .with_velocity([0.0, 0.0, -0.5]),
        );
    }
    let mut sys = bld.build().unwrap();
    sys.run(steps, &mut []).unwrap();
    sys
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn mesh_runs_are_thread_count_independent_and_restart_bitwise() {
    let one = in_pool(1, || pour(1500));
    let two = in_pool(2, || {
        let s = pour(1500);
        assert_eq!(s.step_threads(), 2);
        s
    });
    let touching: usize = (0..one.particles().len())
        .map(|k| one.mesh_contacts(k).len())
        .sum();
    eprintln!("{touching} mesh contacts after 1500 steps");
    assert!(touching > 30, "the spheres must reach the mesh");
    assert!(
        one.checkpoint_bytes() == two.checkpoint_bytes(),
        "1 and 2 threads differ"
    );
    // restart
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mesh.ckpt");
    let mut a = one;
    a.write_checkpoint(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(
        u32::from_le_bytes(bytes[16..20].try_into().unwrap()),
        dem::checkpoint::CHECKPOINT_VERSION_MESH
    );
    let mut r = System::read_checkpoint(&path).unwrap();
    assert!(r.checkpoint_bytes() == a.checkpoint_bytes());
    a.run(500, &mut []).unwrap();
    r.run(500, &mut []).unwrap();
    assert!(
        r.checkpoint_bytes() == a.checkpoint_bytes(),
        "resumed run differs"
    );
    assert_eq!(r.energy(), a.energy());
}

/// The mesh at time t as legacy VTK, read back by an independent reader.
#[test]
fn mesh_vtk_output_reads_back() {
    use vtkio::model::{DataSet, IOBuffer, Piece, VertexNumbers};
    let cube = TriMesh::read_stl(data("cube_ascii.stl")).unwrap();
    let wall = MeshWall::new(cube, 0).with_motion(Motion::Rotation {
        origin: V3::zeros(),
        axis: V3::new(0.0, 0.0, 1.0),
        angular_speed: std::f64::consts::FRAC_PI_2,
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cube.vtk");
    wall.write_vtk(&path, 1.0).unwrap();
    let vtk = vtkio::Vtk::import(&path).unwrap();
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("not poly data")
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    let IOBuffer::F64(pts) = &p.points else {
        panic!("points not f64: {:?}", p.points)
    };
    let expect = wall.vertices_at(1.0);
    assert_eq!(pts.len(), 3 * expect.len());
    for (k, v) in expect.iter().enumerate() {
        assert_eq!(&pts[3 * k..3 * k + 3], v.as_slice());
    }
    // a quarter turn: (1, 0, z) went to (0, 1, z)
    assert!(
        expect
            .iter()
            .any(|v| (v - V3::new(0.0, 1.0, 1.0)).norm() < 1e-15)
    );
    let polys = p.polys.as_ref().expect("triangles");
    let (n, conn) = match polys {
        VertexNumbers::Legacy {
            num_cells,
            vertices,
        } => (*num_cells as usize, vertices.len()),
        VertexNumbers::XML { offsets, .. } => (offsets.len(), 0),
    };
    assert_eq!(n, 12);
    assert!(conn == 0 || conn == 48);
}
