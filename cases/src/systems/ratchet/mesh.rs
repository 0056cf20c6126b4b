//! Mesh walls in the ratchet: `[[mesh]]` tables (see [`crate::framework::mesh`]) whose
//! `motion` is `fixed` or `vibration` (the base's `z_0 + A sin(2 pi f t)`), and
//! `base.kind = "mesh"`, which leaves the wall-sphere base out so that a mesh (e.g. the
//! sawtooth as STL, [`sawtooth_stl`]) is the base. Without `[[mesh]]` tables and with the
//! default `base.kind = "spheres"` the ratchet is built exactly as before.

use super::build::motion;
use super::case::RatchetCase;
use crate::framework::casefile::{CaseError, Fields};
use dem::mesh::MeshWall;
use dem::{Motion, SystemBuilder};
use toml::Spanned;

/// The motion names a ratchet mesh may take besides `fixed`.
pub const MOTIONS: &[&str] = &["vibration"];

/// `base.kind`: `true` for `spheres` (the default), `false` for `mesh`.
pub fn base_kind(f: &Fields<'_>, v: &Option<Spanned<String>>) -> Result<bool, CaseError> {
    match v {
        None => Ok(true),
        Some(s) => match s.get_ref().as_str() {
            "spheres" => Ok(true),
            "mesh" => Ok(false),
            other => Err(f.err(
                Some(s.span()),
                "base.kind",
                format!("\"{other}\""),
                "\"spheres\", \"mesh\" (then the base is the [[mesh]] tables)",
            )),
        },
    }
}

/// Whether a serialised field keeps its default (`base_spheres = true`): left out of
/// `summary.json`, so cases without meshes write what they always wrote.
pub fn is_true(b: &bool) -> bool {
    *b
}

/// The highest point a mesh reaches during the vibration [m] (`-inf` without meshes).
pub fn mesh_top(case: &RatchetCase) -> f64 {
    case.meshes
        .iter()
        .map(|m| {
            m.bounds[1][2]
                + if m.motion == "vibration" {
                    case.amplitude
                } else {
                    0.0
                }
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Adds the case's meshes to the builder (material ids `ids`).
pub fn add_meshes(
    case: &RatchetCase,
    b: &mut SystemBuilder,
    ids: &[dem::MaterialId],
) -> dem::Result<()> {
    for m in &case.meshes {
        let wall =
            MeshWall::new(m.load()?, ids[m.material]).with_motion(if m.motion == "vibration" {
                motion(case)
            } else {
                Motion::Fixed
            });
        b.add_mesh(wall);
    }
    Ok(())
}

/// The case's sawtooth profile as an ASCII STL surface [m]: the teeth's two sides as strips
/// across the device, one tooth beyond each end and one diameter beyond each side (a mesh
/// sees no periodic images: a sphere at a periodic boundary meets the extension instead).
pub fn sawtooth_stl(case: &RatchetCase) -> String {
    use std::fmt::Write as _;
    let (w, a, h) = (case.tooth_length, case.asymmetry, case.tooth_height);
    // the profile's corners: the valleys at multiples of w, the crests a w after them
    let mut xz = Vec::new();
    for k in -1..=case.teeth as i64 {
        let x0 = k as f64 * w;
        xz.push([x0, 0.0]);
        if h > 0.0 {
            xz.push([x0 + a * w, h]);
        }
    }
    xz.push([(case.teeth as f64 + 1.0) * w, 0.0]);
    let (y0, y1) = (-case.d, case.width + case.d);
    let mut s = String::from("solid ratchet_base\n");
    for p in xz.windows(2) {
        let ([xa, za], [xb, zb]) = (p[0], p[1]);
        let q = [[xa, y0, za], [xb, y0, zb], [xb, y1, zb], [xa, y1, za]];
        for t in [[0, 1, 2], [0, 2, 3]] {
            s.push_str("facet normal 0 0 0\nouter loop\n");
            for &i in &t {
                let _ = writeln!(s, "vertex {:?} {:?} {:?}", q[i][0], q[i][1], q[i][2]);
            }
            s.push_str("endloop\nendfacet\n");
        }
    }
    s.push_str("endsolid ratchet_base\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::ratchet::build::build;
    use crate::systems::ratchet::case::{RATCHET_TOML, parse};
    use std::path::Path;

    fn reduced() -> String {
        RATCHET_TOML
            .replace("teeth = 20", "teeth = 4")
            .replace("layers = 10.0", "layers = 1.0")
    }

    #[test]
    fn cases_without_meshes_resolve_and_serialise_as_before() {
        let c = parse(RATCHET_TOML, Path::new("r.toml")).unwrap();
        assert!(c.base_spheres && c.meshes.is_empty());
        let json = serde_json::to_string(&c).unwrap();
        assert!(
            !json.contains("mesh") && !json.contains("base_spheres"),
            "{json}"
        );
        // and such a summary reads back without the new fields
        let back: RatchetCase = serde_json::from_str(&json).unwrap();
        assert!(back.base_spheres && back.meshes.is_empty());
    }

    #[test]
    fn sawtooth_mesh_base_vibrates_and_carries_the_bed() {
        let dir = tempfile::tempdir().unwrap();
        let plain = parse(&reduced(), Path::new("r.toml")).unwrap();
        std::fs::write(dir.path().join("base.stl"), sawtooth_stl(&plain)).unwrap();
        let text = reduced().replace(
            "material = \"soft\"\n\n[box]",
            "material = \"soft\"\nkind = \"mesh\"\n\n[box]",
        ) + "\n[[mesh]]\nfile = \"base.stl\"\nmaterial = \"soft\"\nmotion = \"vibration\"\n";
        let case_path = dir.path().join("ratchet.toml");
        let c = parse(&text, &case_path).unwrap();
        assert!(!c.base_spheres);
        assert_eq!(c.meshes.len(), 1);
        assert!((c.meshes[0].bounds[1][2] - c.tooth_height).abs() < 1e-15);
        let (mut sys, walls) = build(&c, 0).unwrap();
        assert_eq!(walls, 0);
        assert_eq!(sys.meshes().len(), 1);
        assert_eq!(sys.meshes()[0].motion, motion(&c));
        assert_eq!(sys.particles().len(), c.particle_count());
        // the bed lands on the vibrating mesh and stays above it
        let mut touching = 0;
        for _ in 0..60 {
            sys.run(200, &mut []).unwrap();
            touching = (0..sys.particles().len())
                .filter(|&k| !sys.mesh_contacts(k).is_empty())
                .count();
            if touching > 10 {
                break;
            }
        }
        assert!(touching > 10, "only {touching} spheres on the base");
        // nothing below the base's lowest position
        let p = sys.particles();
        for k in 0..p.len() {
            assert!(p.position[k].z > -c.amplitude, "sphere {k} fell through");
        }
    }

    #[test]
    fn bad_mesh_tables_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ratchet.toml");
        let err = |extra: &str| parse(&(reduced() + extra), &path).unwrap_err().to_string();
        let e = err("\n[[mesh]]\nfile = \"missing.stl\"\nmaterial = \"soft\"\n");
        assert!(
            e.contains("ratchet.toml") && e.contains("mesh[0].file") && e.contains("missing.stl"),
            "{e}"
        );
        std::fs::write(
            dir.path().join("b.stl"),
            sawtooth_stl(&parse(&reduced(), &path).unwrap()),
        )
        .unwrap();
        let e = err("\n[[mesh]]\nfile = \"b.stl\"\nmaterial = \"soft\"\nmotion = \"spin\"\n");
        assert!(
            e.contains("mesh[0].motion") && e.contains("\"vibration\""),
            "{e}"
        );
        let e = err("\n[[mesh]]\nfile = \"b.stl\"\nmaterial = \"steel\"\n");
        assert!(e.contains("mesh[0].material"), "{e}");
        let e = err("\n[[mesh]]\nfile = \"b.stl\"\nmaterial = \"soft\"\noffset = [1.0, 2.0]\n");
        assert!(e.contains("mesh[0].offset"), "{e}");
        let text = reduced().replace(
            "material = \"soft\"\n\n[box]",
            "material = \"soft\"\nkind = \"mesh\"\n\n[box]",
        );
        let e = parse(&text, &path).unwrap_err().to_string();
        assert!(e.contains("base.kind"), "{e}");
    }
}
