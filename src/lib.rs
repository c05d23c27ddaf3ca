//! # skyhaul
//!
//! Placement of three UAV base stations, wired into a 5G network by integrated access and
//! backhaul (IAB), over the hole a failed macro cell leaves ("5G Network on Wings", see
//! `SPEC.md`). skyhaul evaluates every candidate placement exhaustively — on the CPU with
//! rayon (f64, the reference) or in WGSL compute shaders through wgpu (f32) — writes the
//! table of every placement's KPIs and reward with its optimum ("Opt"), and trains DQN agents
//! against the cached tables.
//!
//! Data flows one way:
//! `scenario` → `layout`/`mobility` (users per phase) → `propagation`/`antenna` → `gains`
//! (placement-independent, once per phase) → `link` (one placement) → `kpi` → `reward` →
//! `oracle` (all placements through a `backend`) → `table` → `agents`.

pub mod agents;
pub mod antenna;
pub mod backend;
pub mod cli;
pub mod error;
pub mod export;
pub mod gains;
pub mod kpi;
pub mod layout;
pub mod link;
pub mod mobility;
pub mod oracle;
pub mod placement;
pub mod plots;
pub mod propagation;
pub mod reproduce;
pub mod reward;
pub mod rng;
pub mod scenario;
pub mod table;

pub use error::{Error, Result};
pub use scenario::Scenario;
