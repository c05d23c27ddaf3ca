//! `skyhaul reproduce` on a reduced scenario (issue 5 item 6).

#[test]
#[ignore]
fn dev_paper_run() {
    let out = std::env::var("SKYHAUL_REPRO_OUT").unwrap();
    let o = skyhaul::reproduce::ReproduceOptions {
        backend: skyhaul::backend::BackendChoice::Cpu,
        out: out.into(),
        scenario: std::env::var("SKYHAUL_REPRO_SCENARIO").unwrap_or("paper".into()),
        seeds: std::env::var("SKYHAUL_REPRO_SEEDS").map(|s| s.parse().unwrap()).unwrap_or(10),
        ..Default::default()
    };
    let s = skyhaul::reproduce::reproduce(&o).unwrap();
    println!("{s}");
}
