//! Unit tests of the effects, and the face site the other modules' tests use.

use super::*;
use crate::model::{library_effect, library_effect_names};

/// A face site of a 2/4 mm mixture in a 3 cm bed, for the effects' unit tests.
pub(crate) fn site() -> Site {
    Site {
        y: 0.01,
        height: 0.03,
        gamma_dot: 17.0,
        gbar: 20.0,
        temperature: 1e-3,
        dlnt_dy: 35.0,
        diffusivity: 3e-7,
        pressure: 150.0,
        pressure_mean: 250.0,
        d_small: 0.002,
        d_large: 0.004,
        r1: 0.001,
        dbar: 0.5,
        d0: 2e-7,
        w0: 1e-4,
    }
}

/// Every library effect's analytic derivatives agree with finite differences.
#[test]
fn analytic_derivatives_match_finite_differences() {
    let s = site();
    for name in library_effect_names() {
        let e = library_effect(name).unwrap();
        let p: Vec<f64> = e.params().iter().map(|q| q.default * 1.7).collect();
        for &c in &[0.0, 0.3, 0.8, 1.2] {
            let g = -12.0;
            let pairs = [
                (
                    e.diffusivity_factor_dc(&p, &s, c),
                    fd_derivative(|c| e.diffusivity_factor(&p, &s, c), c),
                ),
                (
                    e.strength_dc(&p, &s, c),
                    fd_derivative(|c| e.strength(&p, &s, c), c),
                ),
                (
                    e.velocity_factor_dc(&p, &s, c),
                    fd_derivative(|c| e.velocity_factor(&p, &s, c), c),
                ),
                (
                    e.drift_dc(&p, &s, c) / s.w0,
                    fd_derivative(|c| e.drift(&p, &s, c), c) / s.w0,
                ),
                (
                    e.flux_dc(&p, &s, c, g),
                    fd_derivative(|c| e.flux(&p, &s, c, g), c),
                ),
            ];
            for (a, b) in pairs {
                assert!(
                    (a - b).abs() <= 1e-7 * (1.0 + b.abs()),
                    "{name} c={c}: {a} vs {b}"
                );
            }
        }
    }
}

/// The library effects' vectorised `apply` agrees with the hook-by-hook default.
#[test]
fn specialised_apply_matches_the_hooks() {
    #[derive(Debug)]
    struct ViaHooks<'a>(&'a dyn Effect);
    impl Effect for ViaHooks<'_> {
        fn name(&self) -> &str {
            self.0.name()
        }
        fn explanation(&self) -> &str {
            self.0.explanation()
        }
        fn diffusivity_factor(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.diffusivity_factor(p, s, c)
        }
        fn diffusivity_factor_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.diffusivity_factor_dc(p, s, c)
        }
        fn strength(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.strength(p, s, c)
        }
        fn strength_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.strength_dc(p, s, c)
        }
        fn velocity_factor(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.velocity_factor(p, s, c)
        }
        fn velocity_factor_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.velocity_factor_dc(p, s, c)
        }
        fn drift(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.drift(p, s, c)
        }
        fn drift_dc(&self, p: &[f64], s: &Site, c: f64) -> f64 {
            self.0.drift_dc(p, s, c)
        }
    }
    let sites = vec![site(); 3];
    let c = [0.1, 0.6, 1.3];
    let g = [1.0, -2.0, 3.0];
    for name in library_effect_names() {
        let e = library_effect(name).unwrap();
        let p: Vec<f64> = e.params().iter().map(|q| q.default * 1.3).collect();
        let mut a = FaceTerms::new(3);
        let mut b = FaceTerms::new(3);
        a.reset(2.0);
        b.reset(2.0);
        // Start from non-neutral accumulators to check the product rule.
        for t in [&mut a, &mut b] {
            t.dfac.copy_from_slice(&[1.5, 0.7, 1.1]);
            t.dfac_dc.copy_from_slice(&[0.2, -0.1, 0.3]);
            t.vfac.copy_from_slice(&[0.9, 1.2, 0.4]);
            t.vfac_dc.copy_from_slice(&[-0.3, 0.1, 0.2]);
        }
        e.apply(&p, &sites, &c, &g, &mut a);
        ViaHooks(e.as_ref()).apply(&p, &sites, &c, &g, &mut b);
        for (x, y) in [
            (&a.dfac, &b.dfac),
            (&a.dfac_dc, &b.dfac_dc),
            (&a.strength, &b.strength),
            (&a.strength_dc, &b.strength_dc),
            (&a.vfac, &b.vfac),
            (&a.vfac_dc, &b.vfac_dc),
            (&a.drift, &b.drift),
            (&a.drift_dc, &b.drift_dc),
        ] {
            for (u, v) in x.iter().zip(y.iter()) {
                assert!(
                    (u - v).abs() <= 1e-9 * (1.0 + v.abs()),
                    "{name}: {u} vs {v}"
                );
            }
        }
    }
}

#[test]
fn library_terms_have_the_documented_values() {
    let s = site();
    assert_eq!(Asymmetric.strength(&[3.0], &s, 0.25), 2.25);
    assert_eq!(Saturation.velocity_factor(&[], &s, 0.25), 0.75);
    assert_eq!(LocalShearDiffusion.diffusivity_factor(&[], &s, 0.5), 0.85);
    assert_eq!(LocalShearSegregation.velocity_factor(&[], &s, 0.5), 0.85);
    // d_mix = 0.5*2 + 0.5*4 = 3 mm -> (3/2)^2
    assert!((MixtureDiffusion.diffusivity_factor(&[], &s, 0.5) - 2.25).abs() < 1e-15);
    assert_eq!(DiffusionScale.k_d(&[0.3]), Some(0.3));
    let v = ThermalDiffusion.drift(&[2.0], &s, 0.25);
    assert!((v - 2e-7 * 2.0 * 0.75 * 35.0).abs() < 1e-20);
}
