//! The GPU backend's test binary: the shaders through naga, and the GPU against the CPU
//! reference on a real adapter (SPEC.md 11), with the dynamic traffic model's twin.
//!
//! Its own harness (libtest-mimic), because whether a test can run is known only at run
//! time: the adapter is probed once at the start, and where wgpu finds none, each test that
//! needs one is reported as ignored ("N ignored" in the summary), never as passed. The
//! shader tests need no adapter and always run. A test is listed in its module's `TESTS`
//! (the `tests!` macro); `deny(dead_code)` fails the build for one that is written but not
//! listed.

#![deny(dead_code)]

use libtest_mimic::{Arguments, Trial};
use skyhaul::backend::gpu::GpuEvaluator;
use skyhaul::backend::Evaluator;
use skyhaul::kpi::PlacementKpis;
use skyhaul::oracle::{argmax_reward, rows_from_kpis};
use skyhaul::placement::Placements;
use skyhaul::Scenario;

/// What a test needs to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Needs {
    Nothing,
    Adapter,
}

/// One test: its name, what it needs, the test (which panics to fail).
pub type Test = (&'static str, Needs, fn());

/// `TESTS` of the module it is called in, from `Needs name` pairs.
macro_rules! tests {
    ($($needs:ident $name:ident),* $(,)?) => {
        pub const TESTS: &[crate::Test] = &[$((stringify!($name), crate::Needs::$needs, $name)),*];
    };
}

mod gpu;
mod traffic_gpu;
// Shared with the integration binary; most of it is for the tests there.
#[allow(dead_code)]
#[path = "../integration/util.rs"]
mod util;

/// The GPU evaluator on any adapter (`--backend gpu`), for a test that needs one: the start
/// found an adapter, or the test is ignored and does not run.
pub fn gpu() -> GpuEvaluator {
    GpuEvaluator::new(false).expect("the adapter found at the start")
}

/// A line on stderr (libtest-mimic captures nothing: it shows as the test runs).
pub fn note(msg: &str) {
    eprintln!("{msg}");
}

/// SPEC.md 11: the GPU's Opt placement, scored on the CPU, within this of the CPU's Opt.
const OPT_REWARD_TOL: f64 = 1e-4;

/// SPEC.md 11's Opt rule: the GPU's Opt placement, scored on the CPU, within
/// `OPT_REWARD_TOL` of the CPU's Opt reward. Returns (CPU Opt, GPU Opt, reward gap).
pub fn assert_opt_rule(
    label: &str,
    s: &Scenario,
    p: &Placements,
    cpu: &[PlacementKpis],
    gpu: &[PlacementKpis],
) -> (usize, usize, f64) {
    let (cpu_rows, _) = rows_from_kpis(s, p, cpu);
    let (gpu_rows, _) = rows_from_kpis(s, p, gpu);
    let (ci, gi) = (argmax_reward(&cpu_rows), argmax_reward(&gpu_rows));
    let gap = cpu_rows[ci].reward - cpu_rows[gi].reward;
    assert!(
        gap <= OPT_REWARD_TOL,
        "{label}: GPU Opt {gi} scores {} on the CPU, CPU Opt {ci} {}",
        cpu_rows[gi].reward,
        cpu_rows[ci].reward
    );
    (ci, gi, gap)
}

fn main() {
    let args = Arguments::from_args();
    let adapter = GpuEvaluator::new(false).map(|g| g.adapter());
    let modules = [("gpu", gpu::TESTS), ("traffic_gpu", traffic_gpu::TESTS)];
    let mut trials = Vec::new();
    let mut ignored = 0;
    for (module, tests) in modules {
        for &(name, needs, test) in tests {
            let skip = needs == Needs::Adapter && adapter.is_err();
            ignored += usize::from(skip);
            trials.push(
                Trial::test(format!("{module}::{name}"), move || {
                    test();
                    Ok(())
                })
                .with_ignored_flag(skip),
            );
        }
    }
    match &adapter {
        Ok(a) => note(&format!("GPU tests on {a}")),
        Err(e) => note(&format!(
            "{e}: the {ignored} tests that need an adapter are ignored"
        )),
    }
    libtest_mimic::run(&args, trials).exit();
}
