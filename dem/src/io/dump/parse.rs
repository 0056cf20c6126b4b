//! The text of a dump file: `ITEM:` blocks and the header of each snapshot (timestep, atom
//! count, box); the atom lines are read by [`super::atoms`].

use super::atoms::{Columns, read_atoms};
use super::{DumpError, DumpFrame, ReadOptions};
use std::path::Path;

/// Line cursor that skips blank lines and knows line numbers.
pub(super) struct Lines<'a> {
    it: std::iter::Enumerate<std::str::Lines<'a>>,
    pub(super) path: &'a Path,
    pub(super) last: usize,
    /// Length of the whole text (bytes): bounds what a header may claim before allocating.
    pub(super) text_len: usize,
}

impl<'a> Lines<'a> {
    pub(super) fn next(&mut self) -> Option<(usize, &'a str)> {
        for (k, l) in self.it.by_ref() {
            let t = l.trim();
            if !t.is_empty() {
                self.last = k + 1;
                return Some((k + 1, t));
            }
        }
        None
    }
    fn expect(&mut self, what: &str) -> Result<(usize, &'a str), DumpError> {
        self.next().ok_or_else(|| DumpError::Parse {
            path: self.path.to_path_buf(),
            line: self.last + 1,
            message: format!("unexpected end of file, expected {what}"),
        })
    }
    pub(super) fn err(&self, line: usize, message: String) -> DumpError {
        DumpError::Parse {
            path: self.path.to_path_buf(),
            line,
            message,
        }
    }
}

/// Parses the text of a dump file (`source` names it in errors).
pub fn parse_dump(text: &str, source: &Path) -> Result<Vec<DumpFrame>, DumpError> {
    parse_dump_with(text, source, &ReadOptions::default())
}

/// [`parse_dump`] with read options (a radius per atom type).
pub fn parse_dump_with(
    text: &str,
    source: &Path,
    opts: &ReadOptions,
) -> Result<Vec<DumpFrame>, DumpError> {
    opts.validate()?;
    let mut ln = Lines {
        it: text.lines().enumerate(),
        path: source,
        last: 0,
        text_len: text.len(),
    };
    let mut frames = Vec::new();
    let mut pending_time: Option<f64> = None;
    while let Some((line, l)) = ln.next() {
        let Some(item) = l.strip_prefix("ITEM:") else {
            return Err(ln.err(
                line,
                format!("expected an `ITEM:` line, found `{}`", short(l)),
            ));
        };
        let item = item.trim();
        if item == "TIME" {
            let (k, v) = ln.expect("the time value")?;
            pending_time = Some(parse_f64(v, &ln, k, "TIME")?);
        } else if item == "UNITS" {
            ln.expect("the units")?;
        } else if item == "TIMESTEP" {
            let f = parse_frame(&mut ln, line, pending_time.take(), opts)?;
            frames.push(f);
        } else {
            return Err(ln.err(
                line,
                format!("unexpected `ITEM: {item}` (expected TIMESTEP, TIME or UNITS)"),
            ));
        }
    }
    if frames.is_empty() {
        return Err(ln.err(1, "no `ITEM: TIMESTEP` found: not a dump file".into()));
    }
    Ok(frames)
}

pub(super) fn short(s: &str) -> String {
    if s.len() > 60 {
        format!(
            "{}...",
            &s[..s.char_indices().nth(60).map_or(s.len(), |c| c.0)]
        )
    } else {
        s.to_string()
    }
}

pub(super) fn parse_f64(
    s: &str,
    ln: &Lines<'_>,
    line: usize,
    what: &str,
) -> Result<f64, DumpError> {
    let v: f64 = s
        .parse()
        .map_err(|_| ln.err(line, format!("{what}: `{}` is not a number", short(s))))?;
    if !v.is_finite() {
        return Err(ln.err(line, format!("{what}: `{s}` is not finite")));
    }
    Ok(v)
}

/// The header of one snapshot, from the line after `ITEM: TIMESTEP` to the `ITEM: ATOMS` line.
pub(super) struct FrameHeader {
    pub timestep: u64,
    pub natoms: usize,
    /// Line of the atom count.
    pub natoms_line: usize,
    pub box_lo: [f64; 3],
    pub box_hi: [f64; 3],
    pub periodic: [bool; 3],
}

fn parse_header(ln: &mut Lines<'_>) -> Result<FrameHeader, DumpError> {
    let (k, v) = ln.expect("the timestep")?;
    let timestep: u64 = v.parse().map_err(|_| {
        ln.err(
            k,
            format!("timestep `{}` is not a non-negative integer", short(v)),
        )
    })?;
    let (k, l) = ln.expect("ITEM: NUMBER OF ATOMS")?;
    if !l.starts_with("ITEM: NUMBER OF ATOMS") {
        return Err(ln.err(
            k,
            format!("expected `ITEM: NUMBER OF ATOMS`, found `{}`", short(l)),
        ));
    }
    let (kn, v) = ln.expect("the number of atoms")?;
    let natoms: usize = v.parse().map_err(|_| {
        ln.err(
            kn,
            format!(
                "number of atoms `{}` is not a non-negative integer",
                short(v)
            ),
        )
    })?;
    let (kb, l) = ln.expect("ITEM: BOX BOUNDS")?;
    let Some(flags) = l.strip_prefix("ITEM: BOX BOUNDS") else {
        return Err(ln.err(
            kb,
            format!("expected `ITEM: BOX BOUNDS`, found `{}`", short(l)),
        ));
    };
    let flags: Vec<&str> = flags.split_whitespace().collect();
    if flags.iter().any(|f| matches!(*f, "xy" | "xz" | "yz")) {
        return Err(ln.err(kb, "triclinic boxes (xy xz yz) are not supported".into()));
    }
    let mut periodic = [false; 3];
    if !flags.is_empty() {
        if flags.len() != 3 {
            return Err(ln.err(
                kb,
                format!(
                    "expected 3 boundary flags (e.g. `pp pp ff`), found {}",
                    flags.len()
                ),
            ));
        }
        for (a, f) in flags.iter().enumerate() {
            if f.len() != 2 || !f.chars().all(|c| matches!(c, 'p' | 'f' | 's' | 'm')) {
                return Err(ln.err(
                    kb,
                    format!("boundary flag `{f}` (allowed: two of p, f, s, m, e.g. `pp`)"),
                ));
            }
            periodic[a] = *f == "pp";
        }
    }
    let mut box_lo = [0.0; 3];
    let mut box_hi = [0.0; 3];
    for a in 0..3 {
        let (k, l) = ln.expect("a box bounds line `lo hi`")?;
        let parts: Vec<&str> = l.split_whitespace().collect();
        if parts.len() != 2 {
            return Err(ln.err(
                k,
                format!("box bounds: expected `lo hi`, found `{}`", short(l)),
            ));
        }
        box_lo[a] = parse_f64(parts[0], ln, k, "box lo")?;
        box_hi[a] = parse_f64(parts[1], ln, k, "box hi")?;
        if box_hi[a] <= box_lo[a] {
            return Err(ln.err(
                k,
                format!("box bounds: hi {} <= lo {}", box_hi[a], box_lo[a]),
            ));
        }
    }
    Ok(FrameHeader {
        timestep,
        natoms,
        natoms_line: kn,
        box_lo,
        box_hi,
        periodic,
    })
}

fn parse_frame(
    ln: &mut Lines<'_>,
    line: usize,
    time: Option<f64>,
    opts: &ReadOptions,
) -> Result<DumpFrame, DumpError> {
    let h = parse_header(ln)?;
    let (kh, l) = ln.expect("ITEM: ATOMS")?;
    let Some(cols) = l.strip_prefix("ITEM: ATOMS") else {
        return Err(ln.err(
            kh,
            format!("expected `ITEM: ATOMS ...`, found `{}`", short(l)),
        ));
    };
    let columns: Vec<String> = cols.split_whitespace().map(str::to_string).collect();
    let cols = Columns::find(&columns, ln.path, kh)?;
    let ncols = columns.len();
    // Each atom line holds `ncols` values and separators (at least 2 bytes a column): a count
    // the file has no room for is refused before anything is allocated for it.
    let room = ln.text_len / (2 * ncols.max(1));
    if h.natoms > room {
        return Err(ln.err(
            h.natoms_line,
            format!(
                "NUMBER OF ATOMS {} (timestep {}): the file ({} bytes) has room for at most \
                 {room} atom lines of {ncols} columns",
                h.natoms, h.timestep, ln.text_len
            ),
        ));
    }
    read_atoms(ln, line, time, &h, columns, &cols, opts)
}
