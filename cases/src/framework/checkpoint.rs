//! The one checkpoint file of a run (`checkpoint.bin`): the engine state of the realisation in
//! progress and the recorder state of every realisation, under one checksum and one format
//! version.
//!
//! Layout (little-endian):
//!
//! ```text
//! 16 B  magic "SEGFLOW-CASE-CKP"
//!  4 B  the system's checkpoint format version (System::CHECKPOINT_VERSION)
//!  8 B  layout fingerprint (layout_fingerprint::<S>())
//!  8 B  FNV-1a 64 checksum of everything after this header
//!  8 B  length n of the JSON part
//!  n B  JSON: system, case, realisations finished, recorder in progress, DEM clock
//!  rest the engine's own checkpoint of the realisation in progress (may be empty)
//! ```
//!
//! Floats of the JSON part are stored as bit patterns (`"f:<hex>"`), so a resumed run
//! continues from exactly the saved values. The layout fingerprint is a hash of the field
//! names and value kinds of the whole JSON part (from [`System::layout_sample`]) and of the
//! engine's checkpoint tag and version (`dem:1` for the DEM engine): every system has a test that its fingerprint is the one
//! recorded for its `CHECKPOINT_VERSION`, so a change of layout without a new version fails
//! the suite.

use super::{Engine, System};
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 16] = b"SEGFLOW-CASE-CKP";
const HEADER: usize = 16 + 4 + 8 + 8;

/// The DEM clock of the realisation in progress when the checkpoint was taken.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    /// Engine steps done.
    pub step: u64,
    /// Simulated time [s].
    pub time: f64,
    /// Steps the engine had done when the realisation's sampling started.
    pub start_step: u64,
    /// Samples taken so far.
    pub samples: u64,
}

/// What a checkpoint holds besides the engine state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound(deserialize = "R: serde::de::DeserializeOwned"))]
pub struct Saved<R> {
    /// The system (the case file's `system`).
    pub system: String,
    /// The resolved case as JSON (a resume must use the same case).
    pub case_json: String,
    /// Recorders of the realisations finished, in order.
    pub finished: Vec<R>,
    /// The recorder of the realisation in progress and its clock.
    pub current: Option<(R, Clock)>,
}

use dem::checkpoint::fnv1a;

/// Serde helpers that keep `NaN` (a value not known yet) through a recorder's JSON as `null`
/// (`#[serde(with = "crate::framework::checkpoint::nan_null")]`): `serde_json` writes every
/// non-finite float as `null` and cannot read `null` back as a float, so a recorder holding
/// a `NaN` would write a checkpoint it cannot resume from. Infinities read back as `NaN`.
pub mod nan_null {
    use serde::{Deserialize, Deserializer, Serializer};

    /// `NaN` and infinities as `null`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    /// `null` as `NaN`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// [`nan_null`] for every element of a `Vec<f64>`.
pub mod nan_null_vec {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Each non-finite element as `null`.
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|x| x.is_finite().then_some(*x)))
    }

    /// Each `null` as `NaN`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(d)?
            .into_iter()
            .map(|x| x.unwrap_or(f64::NAN))
            .collect())
    }
}

/// Floats as their bit patterns (`encode`) and back.
pub fn exact_floats(v: &mut serde_json::Value, encode: bool) {
    use serde_json::Value;
    match v {
        Value::Number(n) if encode && n.is_f64() => {
            let x = n.as_f64().expect("f64 number");
            *v = Value::String(format!("f:{:016x}", x.to_bits()));
        }
        Value::String(s) if !encode && s.starts_with("f:") && s.len() == 18 => {
            if let Ok(bits) = u64::from_str_radix(&s[2..], 16)
                && let Some(n) = serde_json::Number::from_f64(f64::from_bits(bits))
            {
                *v = Value::Number(n);
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| exact_floats(x, encode)),
        Value::Object(o) => o.values_mut().for_each(|x| exact_floats(x, encode)),
        _ => {}
    }
}

/// The shape of a JSON value: field names and value kinds (`f` float, `i` integer, `s`
/// string, `b` bool, `-` null), arrays by their first element, object keys sorted.
pub fn shape(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Null => "-".into(),
        Value::Bool(_) => "b".into(),
        Value::Number(n) if n.is_f64() => "f".into(),
        Value::Number(_) => "i".into(),
        Value::String(_) => "s".into(),
        Value::Array(a) => format!("[{}]", a.first().map(shape).unwrap_or_default()),
        Value::Object(o) => {
            let mut keys: Vec<&String> = o.keys().collect();
            keys.sort();
            let parts: Vec<String> = keys
                .iter()
                .map(|k| format!("{k}:{}", shape(&o[*k])))
                .collect();
            format!("{{{}}}", parts.join(","))
        }
    }
}

/// The layout fingerprint of system `S`'s checkpoint.
pub fn layout_fingerprint<S: System>() -> u64 {
    let r = S::layout_sample();
    let clock = Clock {
        step: 1,
        time: 0.5,
        start_step: 1,
        samples: 1,
    };
    let saved = Saved {
        system: S::NAME.to_string(),
        case_json: String::new(),
        finished: vec![r.clone()],
        current: Some((r, clock)),
    };
    let v = serde_json::to_value(&saved).expect("recorder serialises");
    let text = format!(
        "{}:{};{}",
        <S::Engine as Engine>::CHECKPOINT_TAG,
        <S::Engine as Engine>::CHECKPOINT_VERSION,
        shape(&v)
    );
    fnv1a(text.as_bytes())
}

/// Why a checkpoint cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("checkpoint {path}: {reason}")]
pub struct CheckpointError {
    /// The file.
    pub path: std::path::PathBuf,
    /// What is wrong.
    pub reason: String,
}

/// Writes the checkpoint atomically.
/// `saved` has the fields of [`Saved`] (the run loop writes a borrowed copy).
pub fn write<S: System>(
    path: &Path,
    saved: &impl Serialize,
    engine: Option<&S::Engine>,
) -> std::io::Result<()> {
    let mut value = serde_json::to_value(saved).expect("recorder state serialises");
    exact_floats(&mut value, true);
    let json = serde_json::to_vec(&value).expect("recorder state serialises");
    let dem = engine.map(|s| s.checkpoint_bytes()).unwrap_or_default();
    let mut body = Vec::with_capacity(8 + json.len() + dem.len());
    body.extend_from_slice(&(json.len() as u64).to_le_bytes());
    body.extend_from_slice(&json);
    body.extend_from_slice(&dem);
    let mut bytes = Vec::with_capacity(HEADER + body.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&S::CHECKPOINT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&layout_fingerprint::<S>().to_le_bytes());
    bytes.extend_from_slice(&fnv1a(&body).to_le_bytes());
    bytes.extend_from_slice(&body);
    crate::fsutil::write_atomic(path, &bytes)
}

/// What a checkpoint gives back: the recorders and the engine of the realisation in progress.
pub type Restored<S> = (
    Saved<<S as System>::Recorder>,
    Option<<S as System>::Engine>,
);

/// Reads and checks a checkpoint: magic, version, layout, checksum, then the parts.
pub fn read<S: System>(path: &Path) -> Result<Restored<S>, CheckpointError> {
    let bad = |reason: String| CheckpointError {
        path: path.to_path_buf(),
        reason,
    };
    let data = std::fs::read(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    if data.len() < HEADER || &data[..16] != MAGIC {
        return Err(bad(
            "not a segflow case checkpoint (or one written before the case framework: \
             start the run again without --resume)"
                .into(),
        ));
    }
    let u64_at = |i: usize| u64::from_le_bytes(data[i..i + 8].try_into().expect("8 bytes"));
    let version = u32::from_le_bytes(data[16..20].try_into().expect("4 bytes"));
    if version != S::CHECKPOINT_VERSION {
        return Err(bad(format!(
            "format version {version}, this build reads {} for system `{}`",
            S::CHECKPOINT_VERSION,
            S::NAME
        )));
    }
    if u64_at(20) != layout_fingerprint::<S>() {
        return Err(bad(format!(
            "layout {:016x}, this build's layout of format version {version} is {:016x}",
            u64_at(20),
            layout_fingerprint::<S>()
        )));
    }
    let body = &data[HEADER..];
    if fnv1a(body) != u64_at(28) {
        return Err(bad("checksum mismatch: the file is damaged".into()));
    }
    if body.len() < 8 {
        return Err(bad("truncated".into()));
    }
    let n = u64::from_le_bytes(body[..8].try_into().expect("8 bytes"));
    // compared in u64: a damaged length near 2^64 must not wrap
    if n > (body.len() - 8) as u64 {
        return Err(bad(format!(
            "truncated: the recorder part claims {n} bytes, {} follow",
            body.len() - 8
        )));
    }
    let n = n as usize;
    let mut value: serde_json::Value =
        serde_json::from_slice(&body[8..8 + n]).map_err(|e| bad(format!("recorder state: {e}")))?;
    exact_floats(&mut value, false);
    let saved: Saved<S::Recorder> =
        serde_json::from_value(value).map_err(|e| bad(format!("recorder state: {e}")))?;
    if saved.system != S::NAME {
        return Err(bad(format!(
            "written by system `{}`, this case is `{}`",
            saved.system,
            S::NAME
        )));
    }
    let dem_bytes = &body[8 + n..];
    let sys = if dem_bytes.is_empty() {
        None
    } else {
        Some(S::Engine::from_checkpoint_bytes(dem_bytes, path).map_err(|e| bad(e.to_string()))?)
    };
    if saved.current.is_some() != sys.is_some() {
        return Err(bad(
            "the recorder in progress and the engine state do not go together".into(),
        ));
    }
    Ok((saved, sys))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_sees_names_and_kinds_not_values() {
        let a = serde_json::json!({"b": [1.5, 2.0], "a": {"n": 3, "s": "x"}});
        let b = serde_json::json!({"a": {"s": "y", "n": 4}, "b": [7.25]});
        assert_eq!(shape(&a), shape(&b));
        assert_eq!(shape(&a), "{a:{n:i,s:s},b:[f]}");
        let c = serde_json::json!({"a": {"n": 3.5, "s": "x"}, "b": [1.5]});
        assert_ne!(shape(&a), shape(&c));
    }

    #[test]
    fn floats_survive_exactly() {
        let x: f64 = 0.1 + 0.2;
        let mut v = serde_json::json!({"x": x, "k": 3});
        exact_floats(&mut v, true);
        assert!(v["x"].is_string() && v["k"].is_u64());
        exact_floats(&mut v, false);
        assert_eq!(v["x"].as_f64().unwrap().to_bits(), x.to_bits());
    }
}
