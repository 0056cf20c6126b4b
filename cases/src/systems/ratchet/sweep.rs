//! A sweep of the ratchet across one case-file value: the drifts and the extent of separation
//! of every point, where the separation is least, where the drift of each species and of the
//! difference changes sign, and the sweep's table and words.

use super::analyse::RatchetSummary;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One point of a sweep, for [`sweep_analysis`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The varied value (e.g. `h/d`).
    pub value: f64,
    /// Each species' distance over the reference time, over `L`, and its error.
    pub distance: Vec<[f64; 2]>,
    /// The difference's distance over the reference time and its error.
    pub difference: [f64; 2],
    /// `E_s` over the reference time.
    pub extent_of_separation: f64,
}

/// Where a species' direction of transport switches between two swept values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Switch {
    /// Species (or the difference's label).
    pub what: String,
    /// The two values around the switch.
    pub between: [f64; 2],
    /// The zero, linearly interpolated.
    pub at: f64,
    /// Whether both sides lie more than two errors away from zero.
    pub significant: bool,
}

/// The sweep in the terms of the source's Figs. 68-69.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepAnalysis {
    /// Species names, in the order of [`SweepRow::distance`].
    pub species: Vec<String>,
    /// The difference's label.
    pub difference_label: String,
    /// The points in increasing value.
    pub rows: Vec<SweepRow>,
    /// The value where the mean distance of the species is lowest (the source: h/d ~ 0.78),
    /// with that distance.
    pub minimum: [f64; 2],
    /// Sign changes of each species' distance, and of the difference.
    pub switches: Vec<Switch>,
    /// Values where the species move in opposite directions, each more than two errors from
    /// zero (the source: 2:1 at h/d ~ 3.53).
    pub opposite: Vec<f64>,
    /// The value of the largest |difference| and that difference.
    pub largest_difference: [f64; 2],
}

/// The shape of a sweep from its points `(value, summary)`.
pub fn sweep_analysis(points: &[(f64, &RatchetSummary)]) -> Option<SweepAnalysis> {
    let first = points.first()?.1;
    let mut pts: Vec<&(f64, &RatchetSummary)> = points.iter().collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let rows: Vec<SweepRow> = pts
        .iter()
        .map(|(v, s)| SweepRow {
            value: *v,
            distance: s
                .species
                .iter()
                .map(|sp| {
                    [
                        sp.drift.reference_distance_over_length,
                        sp.drift.reference_distance_err,
                    ]
                })
                .collect(),
            difference: [
                s.difference.drift.reference_distance_over_length,
                s.difference.drift.reference_distance_err,
            ],
            extent_of_separation: s.difference.extent_of_separation_reference,
        })
        .collect();
    let mean =
        |r: &SweepRow| r.distance.iter().map(|d| d[0]).sum::<f64>() / r.distance.len() as f64;
    let min = rows
        .iter()
        .min_by(|a, b| mean(a).total_cmp(&mean(b)))
        .expect("at least one row");
    let mut switches = Vec::new();
    let mut names: Vec<String> = first.species.iter().map(|s| s.name.clone()).collect();
    names.push(first.difference.label.clone());
    for (k, what) in names.iter().enumerate() {
        let at = |r: &SweepRow| {
            if k < r.distance.len() {
                r.distance[k]
            } else {
                r.difference
            }
        };
        for w in rows.windows(2) {
            let (a, b) = (at(&w[0]), at(&w[1]));
            if a[0] * b[0] < 0.0 {
                let z = w[0].value + (w[1].value - w[0].value) * a[0] / (a[0] - b[0]);
                switches.push(Switch {
                    what: what.clone(),
                    between: [w[0].value, w[1].value],
                    at: z,
                    significant: a[0].abs() > 2.0 * a[1] && b[0].abs() > 2.0 * b[1],
                });
            }
        }
    }
    let opposite = rows
        .iter()
        .filter(|r| {
            let pos = r.distance.iter().any(|d| d[0] > 2.0 * d[1]);
            let neg = r.distance.iter().any(|d| d[0] < -2.0 * d[1]);
            pos && neg
        })
        .map(|r| r.value)
        .collect();
    let big = rows
        .iter()
        .max_by(|a, b| a.difference[0].abs().total_cmp(&b.difference[0].abs()))
        .expect("at least one row");
    Some(SweepAnalysis {
        species: first.species.iter().map(|s| s.name.clone()).collect(),
        difference_label: first.difference.label.clone(),
        minimum: [min.value, mean(min)],
        largest_difference: [big.value, big.difference[0]],
        switches,
        opposite,
        rows,
    })
}

/// `sweep_ratchet.csv` of a sweep.
pub fn sweep_csv(a: &SweepAnalysis, key: &str) -> String {
    let mut s = key.to_string();
    for n in &a.species {
        let _ = write!(s, ",{n}_distance_over_L,{n}_err");
    }
    let _ = writeln!(s, ",difference_over_L,difference_err,E_s_reference");
    for r in &a.rows {
        let _ = write!(s, "{}", r.value);
        for d in &r.distance {
            let _ = write!(s, ",{},{}", d[0], d[1]);
        }
        let _ = writeln!(
            s,
            ",{},{},{}",
            r.difference[0], r.difference[1], r.extent_of_separation
        );
    }
    s
}

/// The sweep in words.
pub fn sweep_text(a: &SweepAnalysis, key: &str) -> String {
    let mut head = vec![key.to_string()];
    head.extend(a.species.iter().map(|n| format!("{n} x/L")));
    head.push(format!("{} x/L", a.difference_label));
    let mut rows = vec![head];
    for r in &a.rows {
        let mut row = vec![format!("{}", r.value)];
        row.extend(
            r.distance
                .iter()
                .map(|d| format!("{:+.2} +- {:.2}", d[0], d[1])),
        );
        row.push(format!("{:+.2} +- {:.2}", r.difference[0], r.difference[1]));
        rows.push(row);
    }
    let mut out = crate::cli::output::table(&rows);
    let _ = writeln!(
        out,
        "minimum of the mean distance at {key} = {} ({:+.2} L)",
        a.minimum[0], a.minimum[1]
    );
    let _ = writeln!(
        out,
        "largest |{}| at {key} = {} ({:+.2} L)",
        a.difference_label, a.largest_difference[0], a.largest_difference[1]
    );
    for s in &a.switches {
        let _ = writeln!(
            out,
            "{} changes sign between {} and {} (zero at {:.2}){}",
            s.what,
            s.between[0],
            s.between[1],
            s.at,
            if s.significant {
                ""
            } else {
                ", within two errors of zero on one side"
            }
        );
    }
    if !a.opposite.is_empty() {
        let _ = writeln!(
            out,
            "species move in opposite directions (each beyond two errors) at {key} = {:?}",
            a.opposite
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::ratchet::analyse::*;

    fn summary(h: f64, big: f64, small: f64) -> RatchetSummary {
        let dr = |x: f64| Drift {
            velocity: x,
            velocity_err: 0.1,
            blocks: 5,
            block_err: 0.1,
            correlation_err: 0.1,
            tau_int: 0.5,
            replica_velocities: vec![x],
            first_half: [x, 0.1],
            second_half: [x, 0.1],
            steady: true,
            distance_over_length: x,
            reference_distance_over_length: x,
            reference_distance_err: 0.1,
        };
        let sp = |n: &str, x: f64| SpeciesDrift {
            name: n.into(),
            diameter: 1.0,
            density: 1.0,
            count: 1,
            mean_height: 1.0,
            drift: dr(x),
        };
        RatchetSummary {
            name: "r".into(),
            tooth_height_over_d: h,
            asymmetry: 0.9,
            tooth_length_over_d: 3.0,
            gamma: 2.61,
            frequency: 12.0,
            amplitude: 1.0,
            d: 1.0,
            length: 1.0,
            length_over_d: 60.0,
            width_over_d: 5.0,
            layers: 10.0,
            replicas: 1,
            particles: 2,
            wall_spheres: 1,
            dt: 1.0,
            duration: 1.0,
            transient: 0.1,
            reference_time: 200.0,
            species: vec![sp("large", big), sp("small", small)],
            difference: Difference {
                label: "small - big".into(),
                first: 1,
                second: 0,
                drift: dr(small - big),
                extent_of_separation: 0.0,
                extent_of_separation_err: 0.0,
                extent_of_separation_reference: small - big,
            },
            warnings: vec![],
        }
    }

    #[test]
    fn sweep_finds_the_minimum_the_switches_and_opposite_directions() {
        let s = [
            summary(0.0, 0.05, 0.0),
            summary(0.78, -12.0, -4.0),
            summary(2.0, -5.0, -2.0),
            summary(3.53, -1.0, 1.0),
            summary(5.0, 2.0, 1.5),
        ];
        let mut pts: Vec<(f64, &RatchetSummary)> =
            s.iter().map(|s| (s.tooth_height_over_d, s)).collect();
        pts.reverse(); // any order
        let a = sweep_analysis(&pts).unwrap();
        assert_eq!(a.rows[0].value, 0.0);
        assert_eq!(a.minimum, [0.78, -8.0]);
        assert_eq!(a.largest_difference, [0.78, 8.0]);
        assert_eq!(a.opposite, vec![3.53]);
        let large: Vec<&Switch> = a.switches.iter().filter(|s| s.what == "large").collect();
        assert_eq!(large.len(), 2);
        assert_eq!(large[1].between, [3.53, 5.0]);
        assert!((large[1].at - (3.53 + 1.47 / 3.0)).abs() < 1e-12);
        assert!(large[1].significant && !large[0].significant);
        let small: Vec<&Switch> = a.switches.iter().filter(|s| s.what == "small").collect();
        assert_eq!(small.len(), 1);
        assert_eq!(small[0].between, [2.0, 3.53]);
        assert!(sweep_analysis(&[]).is_none());
        let csv = sweep_csv(&a, "base.tooth_height");
        assert_eq!(csv.lines().count(), 6);
        assert!(sweep_text(&a, "h").contains("minimum of the mean distance at h = 0.78"));
    }
}
