//! The dynamic traffic model (docs/TRAFFIC.md): per placement and phase, the phase's
//! arrivals (`phase::arrivals`, the same for every placement) simulated slot by slot over
//! the placement's full-load association, with only the users that have data left active
//! and only their cells on air; KPIs over the sessions.
//!
//! Steps, one file each: `network` (the placement as plain gain matrices), `slots` (the
//! simulation), `sessions` (the KPIs). The GPU twins are `shaders/traffic/network.wgsl` and
//! `shaders/traffic/slots.wgsl` (the `simulate` kernel, `backend::gpu`), which read the same
//! `Network` and give back the same `Outcome`; `sessions` serves both (docs/TRAFFIC.md §T8).

pub mod network;
pub mod sessions;
pub mod slots;

pub use network::{Network, UavBackhaul};
pub use sessions::{session_kpis, throughput_mbps};
pub use slots::{simulate, Case, Outcome, Session, FRAME};

use crate::kpi::PlacementKpis;
use crate::link::Scratch;
use crate::phase::Phase;

/// The KPIs of placement `cand` (global candidate indices; empty for the reference cases)
/// under the phase's traffic: `link::evaluate` for full buffer, else the full-load
/// evaluation for association and drops followed by the slot simulation, under each of the
/// phase's arrival sequences, the KPIs their mean (docs/TRAFFIC.md §T9).
pub fn evaluate(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    PlacementKpis::mean(&evaluate_sequences(ph, cand, sc))
}

/// The KPIs of placement `cand` under each arrival sequence of the phase, in order; for
/// full buffer the one full-buffer evaluation.
pub fn evaluate_sequences(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> Vec<PlacementKpis> {
    let full = crate::link::evaluate(ph, cand, sc);
    if ph.traffic.is_none() {
        return vec![full];
    }
    let net = Network::of_placement(&ph.gains, cand, sc);
    ph.traffic_sequences()
        .map(|t| session_kpis(&ph.gains.region, &simulate(&net, t), full.donor))
        .collect()
}
