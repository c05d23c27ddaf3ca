//! Training one method (DecRL-AE&VAS, one seed, the paper's 1500 + 5 × 500 iterations) on
//! synthetic tables of the paper scenario, so the bench needs no evaluator output; and one
//! gradient step's network passes, batched against one sample at a time.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::Rng;
use skyhaul::agents::dqn::{Dqn, DqnConfig, Transition};
use skyhaul::agents::env::Env;
use skyhaul::agents::minibatch::Minibatch;
use skyhaul::agents::mlp::Mlp;
use skyhaul::agents::train::run;
use skyhaul::agents::Method;
use skyhaul::kpi::PlacementKpis;
use skyhaul::placement::Placements;
use skyhaul::reward::Normalisation;
use skyhaul::table::{PhaseTable, ReferenceKpis, References, TableMeta, TableRow};
use skyhaul::Scenario;

/// A smooth table whose peak moves with the phase (the values are irrelevant to the cost).
fn table(s: &Scenario, p: &Placements, phase: usize) -> PhaseTable {
    let rows: Vec<TableRow> = (0..p.len())
        .map(|index| {
            let c = p.decode(index);
            let m: [f64; 3] = std::array::from_fn(|u| {
                let k = &p.per_uav[u][c[u]];
                1.0 / (1.0 + (k.ix as f64 - phase as f64).abs() + k.iy as f64 + k.iz as f64)
            });
            let reward = m.iter().sum::<f64>() / 3.0;
            TableRow {
                index,
                pos: skyhaul::layout::PerUav::filled(3, [0.0; 3]),
                kpi: PlacementKpis::default(),
                reward,
                m,
            }
        })
        .collect();
    let opt = rows
        .iter()
        .max_by(|a, b| a.reward.total_cmp(&b.reward))
        .cloned()
        .expect("rows");
    let r = ReferenceKpis {
        mc: Default::default(),
        region: Default::default(),
        mean_dl_all: 0.0,
        mean_ul_all: 0.0,
    };
    let meta = TableMeta {
        skyhaul_version: "bench".into(),
        scenario_name: s.name.clone(),
        scenario_hash: s.model_hash(),
        phase,
        placements: rows.len(),
        opt,
        reference: References {
            seven_macro: r.clone(),
            six_macro: r,
        },
        normalisation: Normalisation::over(&[PlacementKpis::default()]),
        backend: "cpu".into(),
        adapter: "synthetic".into(),
        eval_seconds: 0.0,
        fallback: None,
        degenerate: Vec::new(),
        traffic_spread: None,
    };
    PhaseTable { meta, rows }
}

fn bench(c: &mut Criterion) {
    let s = Scenario::paper();
    let p = Placements::new(&s);
    let tables: Vec<PhaseTable> = (0..s.phases.count).map(|ph| table(&s, &p, ph)).collect();
    let env = Env::new(&s, &tables).expect("synthetic tables match the scenario");
    let mut g = c.benchmark_group("agents");
    g.sample_size(10);
    for m in [Method::DecrlAeVas, Method::Crl, Method::HillClimb] {
        g.bench_function(format!("{}_one_seed_4000_iterations", m.name()), |b| {
            b.iter(|| run(&env, &s, m, 0))
        });
    }
    g.finish();
}

/// One gradient step's passes (a batch of 32 states, forward to the taken move and the
/// gradient back) through DecRL-AE&VAS's 7-16-16-27 net: the batched passes, beside the same
/// numbers from 32 one-sample passes, both built for plain x86-64 here; and the whole
/// `Dqn::learn` step of the `tuned` preset (γ = 0), which runs the batched passes in the
/// widest SIMD build the CPU has, and Adam.
fn passes(c: &mut Criterion) {
    let mut rng = skyhaul::rng::stream(1, "bench-dqn", &[]);
    let net = Mlp::new(&[7, 16, 16, 27], 1.0, &mut rng);
    let states: Vec<Vec<f64>> = (0..32)
        .map(|_| (0..7).map(|_| rng.random_range(0.0..1.0)).collect())
        .collect();
    let rows: Vec<usize> = (0..32).map(|_| rng.random_range(0..27)).collect();
    let dout: Vec<f64> = (0..32).map(|_| rng.random_range(-0.05..0.05)).collect();
    let mut grad = vec![0.0; net.params().len()];
    let mut g = c.benchmark_group("dqn_passes");
    let mut mb = Minibatch::default();
    g.bench_function("batch_of_32", |b| {
        b.iter(|| {
            mb.forward(&net, states.iter().map(|s| &s[..]), Some(&rows));
            mb.backward(&net, &rows, &dout, &mut grad);
        })
    });
    let (mut acts, mut scratch, mut d) = (Vec::new(), (Vec::new(), Vec::new()), vec![0.0; 27]);
    g.bench_function("32_one_sample_passes", |b| {
        b.iter(|| {
            for ((s, &r), &e) in states.iter().zip(&rows).zip(&dout) {
                net.forward_outputs(s, &mut acts, Some(&[r]));
                d.fill(0.0);
                d[r] = e;
                net.backward_with(&acts, &d, &mut grad, &mut scratch);
            }
        })
    });
    let settings = skyhaul::agents::AgentSettings::tuned();
    let mut dqn = Dqn::new(DqnConfig::from_settings(&settings, 7, 1), &mut rng);
    for (s, &r) in states.iter().zip(&rows) {
        let (r_s, reward) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
        let (s, s2, a) = (s.clone(), s.clone(), vec![r]);
        dqn.remember(Transition {
            s,
            a,
            r: reward,
            r_s,
            s2,
        });
    }
    g.bench_function("learn_step_tuned", |b| b.iter(|| dqn.learn(&mut rng)));
    g.finish();
}

criterion_group!(benches, bench, passes);
criterion_main!(benches);
