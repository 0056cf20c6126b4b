//! The profile CSV: reading, and the checks of each row (file, line, column, allowed range).

use super::{DataError, EXTRA_COLUMNS, OPTIONAL, REQUIRED, Row, csv_message};
use std::collections::BTreeMap;
use std::path::Path;

/// Reads and parses the CSV; returns the rows and the line of each.
pub(super) fn read_csv(path: &Path, height: f64) -> Result<(Vec<Row>, Vec<u64>), DataError> {
    let file = std::fs::File::open(path).map_err(|source| DataError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(file);
    let csv_err = |e: csv::Error| {
        let line = e.position().map(|p| p.line()).unwrap_or(1);
        let message = csv_message(&e);
        match e.into_kind() {
            csv::ErrorKind::Io(source) => DataError::Read {
                path: path.to_path_buf(),
                source,
            },
            _ => DataError::Csv {
                path: path.to_path_buf(),
                line,
                message,
            },
        }
    };
    let headers = reader.headers().map_err(csv_err)?.clone();
    // Column index of each known column.
    let mut index: BTreeMap<&'static str, usize> = BTreeMap::new();
    for (i, h) in headers.iter().enumerate() {
        let known = REQUIRED
            .iter()
            .chain(OPTIONAL.iter())
            .chain(EXTRA_COLUMNS.iter())
            .find(|k| **k == h);
        match known {
            None => {
                return Err(DataError::UnknownColumn {
                    path: path.to_path_buf(),
                    column: h.to_string(),
                });
            }
            Some(k) => {
                if index.insert(k, i).is_some() {
                    return Err(DataError::DuplicateColumn {
                        path: path.to_path_buf(),
                        column: h.to_string(),
                    });
                }
            }
        }
    }
    for k in REQUIRED {
        if !index.contains_key(k) {
            return Err(DataError::MissingColumn {
                path: path.to_path_buf(),
                column: k,
            });
        }
    }
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(csv_err)?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let get = |col: &'static str| -> Result<Option<f64>, DataError> {
            let Some(&i) = index.get(col) else {
                return Ok(None);
            };
            let text = rec.get(i).unwrap_or("");
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Some(v)),
                _ => Err(DataError::NotANumber {
                    path: path.to_path_buf(),
                    line,
                    column: col,
                    text: text.to_string(),
                }),
            }
        };
        let req = |col: &'static str| get(col).map(|v| v.unwrap_or(f64::NAN));
        let row = Row {
            t: req("t")?,
            y: req("y")?,
            c: req("c")?,
            c_err: req("c_err")?,
            gamma_dot: req("gamma_dot")?,
            temperature: get("T")?,
            vx: get("vx")?,
            phi: get("phi")?,
            extra: {
                let mut m = BTreeMap::new();
                for c in EXTRA_COLUMNS {
                    if let Some(v) = get(c)? {
                        m.insert(c.to_string(), v);
                    }
                }
                m
            },
        };
        check_row(&row, height, path, line)?;
        rows.push(row);
        lines.push(line);
    }
    Ok((rows, lines))
}

/// Range checks of one row.
pub(super) fn check_row(row: &Row, height: f64, path: &Path, line: u64) -> Result<(), DataError> {
    let bad = |column: &'static str, value: f64, allowed: String| DataError::ValueOutOfRange {
        path: path.to_path_buf(),
        line,
        column,
        value,
        allowed,
    };
    let finite = |column: &'static str, v: f64| {
        if v.is_finite() {
            Ok(())
        } else {
            Err(DataError::NotANumber {
                path: path.to_path_buf(),
                line,
                column,
                text: v.to_string(),
            })
        }
    };
    finite("t", row.t)?;
    finite("y", row.y)?;
    finite("c", row.c)?;
    finite("c_err", row.c_err)?;
    finite("gamma_dot", row.gamma_dot)?;
    if row.t < 0.0 {
        return Err(bad("t", row.t, ">= 0 s".into()));
    }
    if !(0.0..=height).contains(&row.y) {
        return Err(bad("y", row.y, format!("0 <= y <= height = {height} m")));
    }
    if row.c_err <= 0.0 {
        return Err(bad("c_err", row.c_err, "> 0".into()));
    }
    if row.gamma_dot < 0.0 {
        return Err(bad("gamma_dot", row.gamma_dot, ">= 0 1/s".into()));
    }
    if let Some(t) = row.temperature {
        finite("T", t)?;
        if t <= 0.0 {
            return Err(bad("T", t, "> 0 m^2/s^2".into()));
        }
    }
    if let Some(v) = row.vx {
        finite("vx", v)?;
    }
    if let Some(p) = row.phi {
        finite("phi", p)?;
        if !(p > 0.0 && p <= 1.0) {
            return Err(bad("phi", p, "0 < phi <= 1".into()));
        }
    }
    for (name, &v) in &row.extra {
        let Some(col) = EXTRA_COLUMNS.iter().copied().find(|c| c == name) else {
            return Err(DataError::UnknownColumn {
                path: path.to_path_buf(),
                column: name.clone(),
            });
        };
        finite(col, v)?;
        let ok = match col {
            "boundary" => (0.0..=1.0).contains(&v),
            "c_err_rep" => v > 0.0,
            "p" | "I" | "D_msd" | "w_s_err" | "D_msd_err" | "p_err" => v >= 0.0,
            _ => true,
        };
        if !ok {
            let allowed = match col {
                "boundary" => "0 <= boundary <= 1",
                "c_err_rep" => "> 0",
                _ => ">= 0",
            };
            return Err(bad(col, v, allowed.into()));
        }
    }
    Ok(())
}
