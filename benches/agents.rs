//! Training one method (DecRL-AE&VAS, one seed, the paper's 1500 + 5 × 500 iterations) on
//! synthetic tables of the paper scenario, so the bench needs no evaluator output.

use criterion::{criterion_group, criterion_main, Criterion};
use skyhaul::agents::env::Env;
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

criterion_group!(benches, bench);
criterion_main!(benches);
