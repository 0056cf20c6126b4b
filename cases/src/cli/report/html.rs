//! Text to HTML: escaping, numbers and intervals from JSON values, base64 for embedded
//! pictures.

use serde_json::Value;
use std::fmt::Write as _;

/// HTML-escaped text (also safe inside attribute values).
pub(super) fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c if c.is_control() && c != '\n' && c != '\t' => {
                let _ = write!(o, "&#{};", c as u32);
            }
            c => o.push(c),
        }
    }
    o
}

/// A number for a table: five significant figures, scientific where large or small; `-`
/// where missing.
pub(super) fn num(v: Option<&Value>) -> String {
    match v {
        Some(Value::Number(n)) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.to_string(),
            (None, Some(0.0)) => "0".into(),
            (None, Some(x)) if x.abs() >= 1e5 || x.abs() < 1e-3 => format!("{x:.4e}"),
            (None, Some(x)) => {
                let digits = (4 - x.abs().log10().floor() as i32).clamp(0, 8) as usize;
                format!("{x:.digits$}")
            }
            _ => "-".into(),
        },
        Some(Value::Null) | None => "-".into(),
        Some(other) => esc(&scalar_text(other)),
    }
}

pub(super) fn interval(v: Option<&Value>) -> String {
    match v.and_then(Value::as_array) {
        Some(a) if a.len() == 2 => format!("[{}, {}]", num(a.first()), num(a.get(1))),
        _ => "-".into(),
    }
}

pub(super) fn scalar_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

pub(super) fn scalar(v: &Value) -> String {
    match v {
        Value::Number(_) => num(Some(v)),
        other => esc(&scalar_text(other)),
    }
}

/// Standard base64 (RFC 4648, with padding), for pictures embedded as data URIs.
pub(super) fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                o.push(A[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                o.push('=');
            }
        }
    }
    o
}
