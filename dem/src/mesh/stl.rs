//! STL reader (ASCII and binary) into a list of facets.
//!
//! Binary STL: an 80-byte header, a `u32` facet count, then 50 bytes per facet (normal,
//! three vertices as `f32`, a `u16` attribute). A file whose length is exactly
//! `84 + 50 count` is read as binary, whatever its header says (some exporters start binary
//! headers with `solid`); otherwise a file starting with `solid` is read as ASCII
//! (`solid` / `facet normal` / `outer loop` / three `vertex x y z` / `endloop` / `endfacet` /
//! `endsolid`, several solids allowed). The normals stored in the file are ignored: the
//! orientation comes from the vertex order. Errors name the file, the line (ASCII) or the
//! 0-based facet index (binary) and what is wrong; a zero-area facet is an error.

use super::geometry::Triangle;
use crate::error::{DemError, Result};
use nalgebra::Vector3;
use std::path::Path;

type V3 = Vector3<f64>;

fn err(path: &Path, location: impl Into<String>, reason: impl Into<String>) -> DemError {
    DemError::MeshFile {
        path: path.to_path_buf(),
        location: location.into(),
        reason: reason.into(),
    }
}

/// Reads the facets (vertex triples) of an STL file.
pub fn read_stl(path: &Path) -> Result<Vec<[V3; 3]>> {
    let bytes = std::fs::read(path).map_err(|source| DemError::Io {
        action: "reading STL file",
        path: path.to_path_buf(),
        source,
    })?;
    parse_stl(path, &bytes)
}

/// Parses STL `bytes` (read from `path`, which names the file in errors).
pub fn parse_stl(path: &Path, bytes: &[u8]) -> Result<Vec<[V3; 3]>> {
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if bytes.len() as u64 == 84 + 50 * count {
            return parse_binary(path, bytes, count as usize);
        }
    }
    let head = bytes.iter().skip_while(|b| b.is_ascii_whitespace());
    let is_ascii = head.take(5).copied().eq(b"solid".iter().copied());
    if is_ascii {
        match std::str::from_utf8(bytes) {
            Ok(text) => return parse_ascii(path, text),
            // binary headers may start with `solid` too: then the length check below speaks
            Err(_) if bytes.len() >= 84 => {}
            Err(e) => {
                let line = 1 + bytes[..e.valid_up_to()]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count();
                return Err(err(path, format!("line {line}"), "not UTF-8 text"));
            }
        }
    }
    if bytes.len() < 84 {
        return Err(err(
            path,
            "header",
            format!(
                "{} bytes: neither ASCII STL (starts with `solid`) nor binary STL (at least 84 bytes)",
                bytes.len()
            ),
        ));
    }
    let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    Err(err(
        path,
        "header",
        format!(
            "binary STL with {count} facets needs {} bytes, the file has {}",
            84 + 50 * count,
            bytes.len()
        ),
    ))
}

fn parse_binary(path: &Path, bytes: &[u8], count: usize) -> Result<Vec<[V3; 3]>> {
    if count == 0 {
        return Err(err(path, "header", "facet count 0: at least one facet"));
    }
    // the length was checked against the count before this allocation
    let mut out = Vec::with_capacity(count);
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    for k in 0..count {
        let base = 84 + 50 * k + 12;
        let mut v = [V3::zeros(); 3];
        for (j, vj) in v.iter_mut().enumerate() {
            let o = base + 12 * j;
            *vj = V3::new(f(o) as f64, f(o + 4) as f64, f(o + 8) as f64);
        }
        check_facet(path, &format!("facet {k}"), &v)?;
        out.push(v);
    }
    Ok(out)
}

fn check_facet(path: &Path, location: &str, v: &[V3; 3]) -> Result<()> {
    if !v.iter().all(|p| p.iter().all(|c| c.is_finite())) {
        return Err(err(path, location, "non-finite vertex coordinate"));
    }
    if Triangle::new(v[0], v[1], v[2]).is_none() {
        return Err(err(
            path,
            location,
            format!(
                "degenerate facet (zero area): vertices {:?}, {:?}, {:?}",
                v[0].as_slice(),
                v[1].as_slice(),
                v[2].as_slice()
            ),
        ));
    }
    Ok(())
}

/// The expected next keyword of the ASCII grammar.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    Solid,
    FacetOrEnd,
    OuterLoop,
    Vertex(usize),
    EndLoop,
    EndFacet,
}

fn parse_ascii(path: &Path, text: &str) -> Result<Vec<[V3; 3]>> {
    let mut out = Vec::new();
    let mut state = Expect::Solid;
    let mut facet = [V3::zeros(); 3];
    let mut facet_line = 0usize;
    for (ln, line) in text.lines().enumerate() {
        let lnum = ln + 1;
        let at = || format!("line {lnum}");
        let mut w = line.split_whitespace();
        let Some(key) = w.next() else { continue };
        let bad = |wanted: &str| {
            err(
                path,
                at(),
                format!("found `{}`, expected {wanted}", line.trim()),
            )
        };
        match state {
            Expect::Solid => {
                if key != "solid" {
                    return Err(bad("`solid NAME`"));
                }
                state = Expect::FacetOrEnd;
            }
            Expect::FacetOrEnd => match key {
                "facet" => {
                    if w.next() != Some("normal") {
                        return Err(bad("`facet normal nx ny nz`"));
                    }
                    facet_line = lnum;
                    state = Expect::OuterLoop;
                }
                "endsolid" => state = Expect::Solid,
                _ => return Err(bad("`facet normal nx ny nz` or `endsolid`")),
            },
            Expect::OuterLoop => {
                if key != "outer" || w.next() != Some("loop") {
                    return Err(bad("`outer loop`"));
                }
                state = Expect::Vertex(0);
            }
            Expect::Vertex(j) => {
                if key != "vertex" {
                    return Err(bad("`vertex x y z`"));
                }
                let mut c = [0.0f64; 3];
                for (ax, ci) in c.iter_mut().enumerate() {
                    let tok = w.next().ok_or_else(|| {
                        err(path, at(), "vertex needs 3 coordinates, found fewer")
                    })?;
                    *ci = tok.parse::<f64>().map_err(|_| {
                        err(
                            path,
                            at(),
                            format!(
                                "vertex coordinate {} `{tok}` is not a number",
                                ["x", "y", "z"][ax]
                            ),
                        )
                    })?;
                }
                if w.next().is_some() {
                    return Err(err(path, at(), "vertex has more than 3 coordinates"));
                }
                facet[j] = V3::from(c);
                state = if j == 2 {
                    Expect::EndLoop
                } else {
                    Expect::Vertex(j + 1)
                };
            }
            Expect::EndLoop => {
                if key != "endloop" {
                    return Err(bad("`endloop` (a facet has exactly 3 vertices)"));
                }
                state = Expect::EndFacet;
            }
            Expect::EndFacet => {
                if key != "endfacet" {
                    return Err(bad("`endfacet`"));
                }
                check_facet(path, &format!("line {facet_line}"), &facet)?;
                out.push(facet);
                state = Expect::FacetOrEnd;
            }
        }
    }
    let n_lines = text.lines().count();
    if state != Expect::Solid {
        return Err(err(
            path,
            format!("line {n_lines}"),
            "file ends inside a solid (missing `endsolid` or an unfinished facet)",
        ));
    }
    if out.is_empty() {
        return Err(err(
            path,
            format!("line {n_lines}"),
            "no facet: at least one",
        ));
    }
    Ok(out)
}
