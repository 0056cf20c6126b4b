//! The widths of a deposit (eq. 4.10): the full width at half maximum of a species'
//! distribution, `W_i`, is the distance between the half-height crossings on either side of
//! the peak bin, linearly interpolated between bin centres, the tray's outside counted as 0
//! (a distribution still above half height at the tray's edge is cut there); the degree of
//! mixing `R = W_large / (W_small + W_large)` (0.5: mixed, <= 0.25: segregated in the
//! source's reading, Fig. 40b).

/// The degree of mixing R of eq. 4.10 at or below which the source calls the deposit segregated.
pub const SEGREGATED_R: f64 = 0.25;

/// Full width at half maximum of a binned distribution, in bins (multiply by the bin width):
/// the half-height crossings on either side of the (first) highest bin, linearly interpolated
/// between bin centres, the outside of the tray counted as 0. `None` for an empty
/// distribution.
pub fn fwhm_bins(f: &[f64]) -> Option<f64> {
    let (peak, &top) = f
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))?;
    if top.is_nan() || top <= 0.0 {
        return None;
    }
    let half = 0.5 * top;
    let at = |k: isize| -> f64 {
        if k < 0 || k as usize >= f.len() {
            0.0
        } else {
            f[k as usize]
        }
    };
    // walking out from the peak, the first bin below half height and its inner neighbour
    let crossing = |dir: isize| -> f64 {
        let mut k = peak as isize;
        while at(k + dir) >= half {
            k += dir;
        }
        let (inner, outer) = (at(k), at(k + dir));
        k as f64 + dir as f64 * (inner - half) / (inner - outer)
    };
    Some(crossing(1) - crossing(-1))
}

/// Eq. 4.10: `R = W_large / (W_small + W_large)`.
pub fn mixing_r(w_small: f64, w_large: f64) -> Option<f64> {
    let sum = w_small + w_large;
    (sum > 0.0 && sum.is_finite()).then(|| w_large / sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fwhm_interpolates_the_half_height_crossings() {
        // peak 40 at bin 2; half 20: left between bins 0 (10) and 1 (30) at 0.5, right
        // between bins 3 (25) and 4 (5) at 3.25
        let w = fwhm_bins(&[10.0, 30.0, 40.0, 25.0, 5.0]).unwrap();
        assert!((w - 2.75).abs() < 1e-12, "{w}");
        // a single full bin: the tray's outside counts as 0, so one bin wide
        assert!((fwhm_bins(&[0.0, 100.0, 0.0]).unwrap() - 1.0).abs() < 1e-12);
        assert!((fwhm_bins(&[100.0]).unwrap() - 1.0).abs() < 1e-12);
        // flat at the edge: cut at the tray's edge, half a bin beyond the last centre
        assert!((fwhm_bins(&[50.0, 50.0]).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(fwhm_bins(&[0.0, 0.0]), None);
        assert_eq!(fwhm_bins(&[]), None);
    }

    #[test]
    fn degree_of_mixing_is_the_large_share_of_the_widths() {
        assert_eq!(mixing_r(1.0, 1.0), Some(0.5));
        assert_eq!(mixing_r(3.0, 1.0), Some(0.25));
        assert_eq!(mixing_r(0.0, 0.0), None);
    }
}
