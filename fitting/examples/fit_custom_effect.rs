//! Add your own effect to the library and watch the error fall.
//!
//! A user-defined effect (through continuum's public `Effect` trait): small particles lifted
//! off the base by an upward drift `v = lambda w0 exp(-y / (3 d_small))` within a few
//! diameters of the wall, with one free parameter `lambda`. Data are generated with that
//! term; the standard library cannot explain them (verdict `unexplained`); with the effect
//! added to the library the diagnosis suggests it and the error falls to the noise.
//!
//! Run: `cargo run --release -p segflow-fitting --example fit_custom_effect`

use continuum::{Effect, Model, ParamSpec, Site};
use fitting::synth::{SynthSpec, synthesize};
use fitting::{DiagnoseOptions, Library, diagnose, diagnose_auto};
use std::sync::Arc;

/// Upward drift of the small species near the base (m/s): `lambda w0 exp(-y / (3 d_small))`,
/// `w0 = (D0/R1)(1 - dbar)` the model's segregation-velocity scale.
#[derive(Debug, Clone, Copy)]
struct WallLift;

impl Effect for WallLift {
    fn name(&self) -> &str {
        "wall_lift"
    }

    fn explanation(&self) -> &str {
        "small particles are lifted off the base within a few diameters (wall-induced drift)"
    }

    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "lambda",
            1.0,
            0.0,
            100.0,
            false,
            "lift strength relative to the segregation velocity scale w0 (dimensionless)",
        )]
    }

    fn drift(&self, p: &[f64], s: &Site, _c: f64) -> f64 {
        p[0] * s.w0 * (-s.y / (3.0 * s.d_small)).exp()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Data with the hidden term: beta = 2, lambda = 1, noise 0.015.
    let truth = Model::linear().with_effect(Box::new(WallLift))?;
    let spec = SynthSpec::reference_layout("wall-lift-demo", 42);
    let data = synthesize(&truth, &[2.0, 1.0], &spec)?;

    println!("1. the standard library alone (--auto):");
    let std_run = diagnose_auto(&data, &Model::linear(), &DiagnoseOptions::default())?;
    for s in &std_run.steps {
        println!(
            "   {:40} chi2_red {:9.3}  RMSE {:.4}",
            s.effects.join(" + "),
            s.chi2_red,
            s.rmse
        );
    }
    println!("   verdict: {}", std_run.last().summary);

    println!("\n2. with `wall_lift` added to the library:");
    let opts = DiagnoseOptions {
        library: Library::standard().with(Arc::new(|| Box::new(WallLift))),
        ..DiagnoseOptions::default()
    };
    let d = diagnose(&data, &Model::linear(), &opts)?;
    println!("   verdict: {}", d.summary);
    let run = diagnose_auto(&data, &Model::linear(), &opts)?;
    for s in &run.steps {
        println!(
            "   {:40} chi2_red {:9.3}  RMSE {:.4}",
            s.effects.join(" + "),
            s.chi2_red,
            s.rmse
        );
    }
    let fit = run.final_fit();
    for p in &fit.params {
        let interval = match p.ci95 {
            Some([lo, hi]) => format!("[{lo:.4}, {hi:.4}]"),
            None => "none (at a bound)".to_string(),
        };
        println!(
            "   {} = {:.4} (95% interval {interval}; truth {})",
            p.name,
            p.value,
            if p.name == "beta" { 2.0 } else { 1.0 }
        );
    }
    println!("   final verdict: {}", run.last().verdict.as_str());
    Ok(())
}
