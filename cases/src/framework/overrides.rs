//! Changing a case file from the command line: `--set KEY=VALUE` and the values of a sweep
//! (`--vary KEY=V1,V2,...`).
//!
//! KEY is the dotted path of a field as written in the case file (`chute.length`,
//! `mixture.species[1].diameter`: `[i]` picks the i-th entry of an array of tables or of an
//! array); VALUE is a TOML literal (`2.5`, `"flat"`, `[0.1, 0.2]`, `true`), and a bare word
//! such as `flat` is taken as the string `"flat"`. The edit is made on the file's own text
//! (its comments and layout kept), so the case the system parses, and the `case.toml` a run
//! writes, is the user's file with those values changed. A key the file does not have is
//! added to its table; the system's parser then accepts it or names it as unknown.

use super::casefile::CaseError;
use std::path::Path;
use std::str::FromStr;
use toml_edit::{DocumentMut, Item, Value};

/// One `KEY=VALUE`.
#[derive(Debug, Clone)]
pub struct Override {
    /// Dotted path of the field.
    pub key: String,
    /// The value.
    pub value: Value,
}

impl Override {
    /// The value as a TOML literal (without surrounding whitespace or comments).
    pub fn literal(&self) -> String {
        literal(&self.value)
    }
}

/// The value as a TOML literal.
pub fn literal(v: &Value) -> String {
    v.clone().decorated("", "").to_string()
}

/// The value as a number, when it is one.
pub fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f.value()),
        Value::Integer(i) => Some(*i.value() as f64),
        _ => None,
    }
}

/// One path segment: a key and an optional index.
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    key: String,
    index: Option<usize>,
}

fn segments(key: &str) -> Result<Vec<Segment>, String> {
    if key.trim().is_empty() {
        return Err("an empty key (expected KEY=VALUE, e.g. chute.length=2.0)".into());
    }
    key.split('.')
        .map(|part| {
            let (name, index) = match part.find('[') {
                Some(open) => {
                    let close = part
                        .strip_suffix(']')
                        .ok_or_else(|| format!("`{part}`: an index is written `name[i]`"))?;
                    let i = close[open + 1..]
                        .parse::<usize>()
                        .map_err(|_| format!("`{part}`: the index must be a whole number >= 0"))?;
                    (&part[..open], Some(i))
                }
                None => (part, None),
            };
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(format!(
                    "`{part}` in `{key}` is not a key (letters, digits, `_` and `-`; segments \
                     joined by `.`)"
                ));
            }
            Ok(Segment {
                key: name.to_string(),
                index,
            })
        })
        .collect()
}

fn bare_word(s: &str) -> bool {
    !s.is_empty()
        && s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '+'))
        && !matches!(s, "true" | "false" | "inf" | "nan")
}

/// Parses a TOML literal; a bare word is a string.
pub fn parse_value(s: &str) -> Result<Value, String> {
    let t = s.trim();
    if bare_word(t) {
        return Ok(Value::from(t));
    }
    Value::from_str(t).map_err(|_| {
        format!(
            "`{t}` is not a TOML value (numbers as `2.5`, strings as `\"flat\"` or a bare word, \
             arrays as `[1, 2]`, booleans as `true`)"
        )
    })
}

/// Parses `KEY=VALUE`.
pub fn parse_set(arg: &str) -> Result<Override, String> {
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| format!("`{arg}`: expected KEY=VALUE, e.g. chute.length=2.0"))?;
    segments(key.trim())?;
    Ok(Override {
        key: key.trim().to_string(),
        value: parse_value(value)?,
    })
}

/// Parses `KEY=V1,V2,...` (a TOML array's elements; bare words are strings).
pub fn parse_vary(arg: &str) -> Result<(String, Vec<Value>), String> {
    let (key, rhs) = arg
        .split_once('=')
        .ok_or_else(|| format!("`{arg}`: expected KEY=V1,V2,..., e.g. chute.length=0.3,0.6,1.0"))?;
    let key = key.trim();
    segments(key)?;
    let values: Vec<Value> = match Value::from_str(&format!("[{rhs}]")) {
        Ok(Value::Array(a)) => a.iter().cloned().collect(),
        _ => rhs.split(',').map(parse_value).collect::<Result<_, _>>()?,
    };
    if values.is_empty() {
        return Err(format!("`{arg}`: no values to sweep over"));
    }
    for (i, a) in values.iter().enumerate() {
        if values[..i].iter().any(|b| literal(a) == literal(b)) {
            return Err(format!("`{arg}`: the value {} is given twice", literal(a)));
        }
    }
    Ok((key.to_string(), values))
}

fn invalid(path: &Path, key: &str, value: &str, allowed: &str) -> CaseError {
    CaseError::Invalid {
        path: path.to_path_buf(),
        line: 0,
        field: key.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

/// Applies `sets` in order to case text `text` (from `path`, named in errors).
pub fn apply(text: &str, path: &Path, sets: &[Override]) -> Result<String, CaseError> {
    if sets.is_empty() {
        return Ok(text.to_string());
    }
    let mut doc = DocumentMut::from_str(text).map_err(|e| CaseError::Parse {
        path: path.to_path_buf(),
        line: e
            .span()
            .map(|s| super::casefile::line_of(text, s.start))
            .unwrap_or(0),
        message: e.message().trim().to_string(),
    })?;
    for o in sets {
        let segs = segments(&o.key).map_err(|m| invalid(path, &o.key, "", &m))?;
        set(doc.as_item_mut(), &segs, &o.value)
            .map_err(|m| invalid(path, &o.key, &o.literal(), &m))?;
    }
    Ok(doc.to_string())
}

/// Sets the field at `segs` below `item` to `value`, keeping the old value's decoration.
fn set(item: &mut Item, segs: &[Segment], value: &Value) -> Result<(), String> {
    let (seg, rest) = segs.split_first().expect("at least one segment");
    let table = item
        .as_table_like_mut()
        .ok_or_else(|| format!("`{}` sits below a value that is not a table", seg.key))?;
    if table.get(&seg.key).is_none() {
        if seg.index.is_some() {
            return Err(format!(
                "the case has no `{}` to index (an index needs an existing array)",
                seg.key
            ));
        }
        if rest.is_empty() {
            table.insert(&seg.key, Item::Value(value.clone()));
            return Ok(());
        }
        table.insert(&seg.key, Item::Table(toml_edit::Table::new()));
    }
    let child = table.get_mut(&seg.key).expect("present");
    let target: &mut Item = match seg.index {
        None => child,
        Some(i) => match child {
            Item::ArrayOfTables(a) => {
                let n = a.len();
                let t = a.get_mut(i).ok_or_else(|| {
                    format!("`{}` has {n} entries, index {i} is outside 0..{n}", seg.key)
                })?;
                return if rest.is_empty() {
                    Err(format!(
                        "`{}[{i}]` is a table; name one of its fields",
                        seg.key
                    ))
                } else {
                    let mut it = Item::Table(std::mem::take(t));
                    let r = set(&mut it, rest, value);
                    *t = it.into_table().expect("stays a table");
                    r
                };
            }
            Item::Value(Value::Array(a)) => {
                let n = a.len();
                let slot = a.get_mut(i).ok_or_else(|| {
                    format!("`{}` has {n} entries, index {i} is outside 0..{n}", seg.key)
                })?;
                if rest.is_empty() {
                    let decor = slot.decor().clone();
                    *slot = value.clone();
                    *slot.decor_mut() = decor;
                    return Ok(());
                }
                return match slot {
                    Value::InlineTable(t) => {
                        let mut it = Item::Value(Value::InlineTable(std::mem::take(t)));
                        let r = set(&mut it, rest, value);
                        if let Item::Value(Value::InlineTable(back)) = it {
                            *t = back;
                        }
                        r
                    }
                    _ => Err(format!("`{}[{i}]` is not a table", seg.key)),
                };
            }
            _ => return Err(format!("`{}` is not an array", seg.key)),
        },
    };
    if rest.is_empty() {
        match target {
            Item::Value(old) => {
                let decor = old.decor().clone();
                *old = value.clone();
                *old.decor_mut() = decor;
                Ok(())
            }
            _ => Err("this is a table, not a value; name one of its fields".into()),
        }
    } else {
        set(target, rest, value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASE: &str = "version = 1\nsystem = \"x\"\n\n[chute]\nlength = 1.0 # m\nangle = 25\n\n\
                        [[species]]\nd = 1.0\n[[species]]\nd = 2.0\n\n[grid]\nn = [1, 2, 3]\n";

    fn apply_one(s: &str) -> Result<String, CaseError> {
        apply(CASE, Path::new("c.toml"), &[parse_set(s).unwrap()])
    }

    #[test]
    fn sets_a_value_in_place_keeping_comments_and_lines() {
        let out = apply_one("chute.length=2.5").unwrap();
        assert!(out.contains("length = 2.5 # m"), "{out}");
        assert_eq!(out.lines().count(), CASE.lines().count());
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["chute"]["length"].as_float(), Some(2.5));
    }

    #[test]
    fn indexes_arrays_of_tables_and_arrays() {
        let out = apply_one("species[1].d=3.0").unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["species"][1]["d"].as_float(), Some(3.0));
        assert_eq!(v["species"][0]["d"].as_float(), Some(1.0));
        let out = apply_one("grid.n[2]=7").unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["grid"]["n"][2].as_integer(), Some(7));
    }

    #[test]
    fn adds_missing_keys_and_tables() {
        let out = apply_one("chute.width=0.1").unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["chute"]["width"].as_float(), Some(0.1));
        let out = apply_one("baffle.shape=flat").unwrap();
        let v: toml::Value = toml::from_str(&out).unwrap();
        assert_eq!(v["baffle"]["shape"].as_str(), Some("flat"));
    }

    #[test]
    fn bad_paths_are_named() {
        let e = apply_one("species[5].d=1").unwrap_err().to_string();
        assert!(
            e.contains("species[5].d") && e.contains("outside 0..2"),
            "{e}"
        );
        let e = apply_one("chute.length.x=1").unwrap_err().to_string();
        assert!(e.contains("not a table"), "{e}");
        let e = apply_one("chute=1").unwrap_err().to_string();
        assert!(e.contains("table, not a value"), "{e}");
        assert!(parse_set("chute.length").unwrap_err().contains("KEY=VALUE"));
        assert!(parse_set("chute..length=1").is_err());
        assert!(
            parse_set("chute.length=[1,")
                .unwrap_err()
                .contains("not a TOML value")
        );
    }

    #[test]
    fn vary_lists_numbers_strings_and_arrays() {
        let (k, v) = parse_vary("chute.length=0.3,0.6, 1").unwrap();
        assert_eq!(k, "chute.length");
        assert_eq!(
            v.iter().map(number).collect::<Vec<_>>(),
            vec![Some(0.3), Some(0.6), Some(1.0)]
        );
        let (_, v) = parse_vary("baffle.shape=flat,S,\"reverse_s\"").unwrap();
        let l: Vec<String> = v.iter().map(literal).collect();
        assert_eq!(l, ["\"flat\"", "\"S\"", "\"reverse_s\""]);
        let (_, v) = parse_vary("grid.n=[1,2],[3,4]").unwrap();
        assert_eq!(v.len(), 2);
        assert!(parse_vary("a=1,1").unwrap_err().contains("twice"));
        assert!(parse_vary("a=").is_err());
    }
}
