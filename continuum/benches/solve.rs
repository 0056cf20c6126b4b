//! Criterion benchmarks of the 1D solver: `continuum::steady` (solve to steady state on the
//! default grid), `continuum::dataset/<model>` (a reference-dataset-shaped solve, 13 output
//! times to 240 s), and `continuum::tridiag/<n>` (the O(n) Thomas solve against faer's
//! sparse LU on the same tridiagonal matrix).

// criterion_group! generates undocumented functions.
#![allow(missing_docs)]

use continuum::tridiag::Tridiag;
use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins, solve_steady};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use std::hint::black_box;

fn mixture() -> Mixture {
    Mixture {
        d_small: 0.002,
        d_large: 0.004,
    }
}

fn steady(c: &mut Criterion) {
    let model = Model::from_names(&["saturation"]).unwrap();
    let p = Problem::well_mixed(mixture(), FlowProfile::uniform(0.03, 20, 20.0), 0.6);
    let opts = SolverOptions::default();
    c.bench_function("continuum::steady", |b| {
        b.iter(|| solve_steady(&model, black_box(&[3.0]), &p, &opts).unwrap())
    });
}

fn dataset(c: &mut Criterion) {
    let times: Vec<f64> = (0..=12).map(|k| 20.0 * k as f64).collect();
    let p = Problem::well_mixed(mixture(), FlowProfile::uniform(0.03, 20, 20.0), 0.5);
    let opts = SolverOptions::default();
    let mut g = c.benchmark_group("continuum::dataset");
    for (name, effects, params) in [
        ("linear", vec![], vec![2.5]),
        ("saturation", vec!["saturation"], vec![3.0]),
        ("asymmetric", vec!["asymmetric"], vec![1.0, 3.0]),
    ] {
        let model = Model::from_names(&effects).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| solve_bins(&model, black_box(&params), &p, &times, &opts).unwrap())
        });
    }
    g.finish();
}

/// A Newton matrix of the 1D solver's shape: diagonally dominant M-matrix.
fn matrix(n: usize) -> Tridiag {
    let mut t = Tridiag::new(n);
    for i in 0..n {
        t.diag[i] = 3.0 + 0.01 * i as f64;
        t.sub[i] = if i > 0 { -1.2 } else { 0.0 };
        t.sup[i] = if i + 1 < n { -0.8 } else { 0.0 };
    }
    t
}

fn tridiag(c: &mut Criterion) {
    let mut g = c.benchmark_group("continuum::tridiag");
    for n in [60usize, 120, 480] {
        g.throughput(Throughput::Elements(n as u64));
        let t = matrix(n);
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        g.bench_with_input(BenchmarkId::new("thomas_factor_solve", n), &n, |b, _| {
            let mut m = t.clone();
            let mut x = rhs.clone();
            b.iter(|| {
                x.copy_from_slice(&rhs);
                m.factor().unwrap();
                m.solve_in_place(black_box(&mut x));
            })
        });
        let trip: Vec<Triplet<usize, usize, f64>> = (0..n)
            .flat_map(|i| {
                let mut v = vec![Triplet::new(i, i, t.diag[i])];
                if i > 0 {
                    v.push(Triplet::new(i, i - 1, t.sub[i]));
                }
                if i + 1 < n {
                    v.push(Triplet::new(i, i + 1, t.sup[i]));
                }
                v
            })
            .collect();
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).unwrap();
        g.bench_with_input(BenchmarkId::new("faer_sparse_lu", n), &n, |b, _| {
            b.iter(|| {
                let lu = a.sp_lu().unwrap();
                let mut x = faer::Mat::<f64>::from_fn(n, 1, |i, _| rhs[i]);
                lu.solve_in_place(x.as_mut());
                black_box(x)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, steady, dataset, tridiag);
criterion_main!(benches);
