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
/// evaluation for association and drops followed by the slot simulation.
pub fn evaluate(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    let full = crate::link::evaluate(ph, cand, sc);
    let Some(t) = &ph.traffic else {
        return full;
    };
    let net = Network::of_placement(&ph.gains, cand, sc);
    let out = simulate(&net, t);
    session_kpis(&ph.gains.region, &out, full.donor)
}
