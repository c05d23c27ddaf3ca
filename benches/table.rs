//! The paper table (phase 0, 18 928 placements) per backend: the evaluation alone
//! (`evaluate_all` on gains built once) and the whole `oracle::build_phase` (users, gains,
//! every placement, rewards, reference cases), plus `Phase::new` (gains and candidate sums) on its own.
//!
//! `cpu` always runs; `gpu` runs on whatever adapter wgpu finds (a software adapter too, so
//! that its ratio to rayon is measured) and prints a visible reason when there is none.

use criterion::{criterion_group, criterion_main, Criterion};
use skyhaul::backend::cpu::CpuEvaluator;
use skyhaul::backend::gpu::GpuEvaluator;
use skyhaul::backend::Evaluator;
use skyhaul::mobility::phase_users;
use skyhaul::oracle::build_phase;
use skyhaul::phase::Phase;
use skyhaul::placement::Placements;
use skyhaul::Scenario;

fn backends() -> Vec<Box<dyn Evaluator>> {
    let mut v: Vec<Box<dyn Evaluator>> = vec![Box::new(CpuEvaluator)];
    match GpuEvaluator::new(false) {
        Ok(g) => {
            eprintln!("gpu bench on {}", g.adapter());
            v.push(Box::new(g));
        }
        Err(e) => eprintln!("SKIPPED gpu bench: no GPU adapter: {e}"),
    }
    v
}

fn paper_table(c: &mut Criterion) {
    let s = Scenario::paper();
    let p = Placements::new(&s);
    let users = phase_users(&s, 0);
    let gains = Phase::new(&s, 0, &users, false, Some(&p));
    let backends = backends();

    let mut eval = c.benchmark_group("paper_phase0_evaluate_all");
    eval.sample_size(10);
    for b in &backends {
        // Warm-up outside the timing: the GPU context (device, pipelines) is built once per
        // process and is not part of a table's cost.
        b.evaluate_all(&gains, &p, &|_| {}).expect("warm-up");
        eval.bench_function(b.name(), |bench| {
            bench.iter(|| b.evaluate_all(&gains, &p, &|_| {}).expect("evaluate_all"))
        });
    }
    eval.finish();

    let mut table = c.benchmark_group("paper_phase0_build_phase");
    table.sample_size(10);
    for b in &backends {
        table.bench_function(b.name(), |bench| {
            bench.iter(|| build_phase(&s, 0, b.as_ref(), false, &|_| {}).expect("build_phase"))
        });
    }
    table.finish();

    let mut g = c.benchmark_group("paper_phase0_gains");
    g.sample_size(10);
    g.bench_function("Phase::new", |bench| {
        bench.iter(|| Phase::new(&s, 0, &users, false, Some(&p)))
    });
    g.finish();
}

criterion_group!(benches, paper_table);
criterion_main!(benches);
