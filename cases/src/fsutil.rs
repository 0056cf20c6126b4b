//! File-system helpers shared by every writer: atomic writes so that nothing already written
//! is lost or left half-written when a run fails or is interrupted.
//!
//! The atomic write is the workspace's one, [`fsio::write_atomic`] (also behind the engine's
//! checkpoints and the fitting crate's writers): temporary sibling `.<name>.tmp-<pid>` in the
//! same directory (same file system, so the rename is atomic), flushed to disk, renamed over
//! the target; on failure the temporary file is removed and an existing target is untouched.

pub use fsio::write_atomic;

/// The first place where two JSON documents differ, in words: `` `mixture.species[1].diameter`
/// is 0.004 in the checkpoint, 0.005 now ``. `None` when they are equal (or either is not
/// JSON). Used to say which case-file value a resume disagrees with.
pub fn first_json_difference(saved: &str, now: &str) -> Option<String> {
    let a: serde_json::Value = serde_json::from_str(saved).ok()?;
    let b: serde_json::Value = serde_json::from_str(now).ok()?;
    diff(&a, &b, String::new())
}

fn diff(a: &serde_json::Value, b: &serde_json::Value, at: String) -> Option<String> {
    use serde_json::Value;
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, va) in x {
                match y.get(k) {
                    Some(vb) => {
                        if let Some(d) = diff(va, vb, join(k)) {
                            return Some(d);
                        }
                    }
                    None => return Some(format!("`{}` is in the checkpoint only", join(k))),
                }
            }
            y.keys()
                .find(|k| !x.contains_key(*k))
                .map(|k| format!("`{}` is new", join(k)))
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (va, vb))| diff(va, vb, format!("{at}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!(
            "`{}` is {} in the checkpoint, {} now",
            if at.is_empty() { "the case" } else { &at },
            short_json(a),
            short_json(b)
        )),
    }
}

fn short_json(v: &serde_json::Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(60).collect::<String>())
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_difference_names_the_field() {
        let a = r#"{"mixture":{"species":[{"d":0.004},{"d":0.002}]},"seed":7}"#;
        let b = r#"{"mixture":{"species":[{"d":0.004},{"d":0.003}]},"seed":7}"#;
        assert_eq!(
            first_json_difference(a, b).unwrap(),
            "`mixture.species[1].d` is 0.002 in the checkpoint, 0.003 now"
        );
        assert_eq!(first_json_difference(a, a), None);
    }
}
