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
//! `scenario` → `layout`/`mobility` (users per phase) → `propagation`/`antenna` → `phase`
//! (placement-independent gains and sums, once per phase) → `link` (one placement) → `kpi` →
//! `reward` → `oracle` (all placements through a `backend`) → `table` → `agents` →
//! `reproduce` (figures and report).
//!
//! ```
//! use skyhaul::{backend::cpu::CpuEvaluator, oracle::build_phase, Scenario};
//!
//! // The paper scenario with a 2 × 2 grid per UAV: 2·2·2 candidates each, 512 placements.
//! let s = Scenario::from_toml(r#"
//!     [candidates]
//!     uav1 = { x_m = [257.0, 428.0], y_m = [-342.0, -171.0] }
//!     uav2 = { x_m = [-428.0, -257.0], y_m = [-342.0, -171.0] }
//!     uav3 = { x_m = [-85.0, 85.0], y_m = [171.0, 342.0] }
//! "#)?;
//! let table = build_phase(&s, 0, &CpuEvaluator, false, &|_| {})?;
//! assert_eq!(table.rows.len(), 512);
//! let opt = &table.meta.opt;
//! assert!(table.rows.iter().all(|r| r.reward <= opt.reward));
//! println!("Opt #{} at {:?}: reward {:.4}", opt.index, opt.pos, opt.reward);
//! # Ok::<(), skyhaul::Error>(())
//! ```

// Inputs: the scenario and what it places.
pub mod bytes;
pub mod error;
pub mod layout;
pub mod mobility;
pub mod placement;
pub mod rng;
pub mod scenario;

// The radio model, per link.
pub mod antenna;
pub mod log2;
pub mod propagation;
pub mod simd;

// Per phase, then per placement.
pub mod degenerate;
pub mod kpi;
pub mod link;
pub mod phase;
pub mod reward;
pub mod traffic;

// Every placement of a phase: backends, the oracle, its table.
pub mod backend;
pub mod export;
pub mod oracle;
pub mod table;

// Learners and the reproduction of the paper.
pub mod agents;
pub mod plots;
pub mod reproduce;
pub mod stats;
pub mod study;

// Around it all: files, interrupts, progress, the command line.
pub mod cli;
pub mod interrupt;
pub mod io;
pub mod memory;
pub mod progress;

pub use error::{Error, Result};
pub use scenario::Scenario;
