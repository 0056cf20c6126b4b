//! Results do not depend on the thread count: candidates and starts run in parallel, and are
//! collected in a fixed order.

use continuum::Model;
use fitting::synth::{SynthSpec, synthesize};
use fitting::{DiagnoseOptions, diagnose};

fn spec(name: &str, seed: u64) -> SynthSpec {
    SynthSpec::reference_layout(name, seed)
}

#[test]
fn diagnosis_does_not_depend_on_the_thread_count() {
    let ds = synthesize(
        &Model::from_names(&["saturation"]).unwrap(),
        &[2.0],
        &spec("syn-threads", 9),
    )
    .unwrap();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let d = diagnose(&ds, &Model::linear(), &DiagnoseOptions::default()).unwrap();
                serde_json::to_string(&d.to_json()).unwrap()
            })
    };
    assert_eq!(run(1), run(3));
}
