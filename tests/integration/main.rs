//! The one integration-test binary: real CLI runs in temp dirs, the README's examples as
//! printed, hand-computed golden cases, CPU/GPU parity, shader validation, bad and hostile
//! inputs, out-of-range scenario values.

mod cli;
mod degenerate;
mod design;
mod fuzz_corpus;
mod golden;
mod gpu;
mod hostile;
mod presets;
mod properties;
mod ranges;
mod readme;
mod reproduce;
mod tables;
mod traffic;
mod traffic_gpu;
mod traffic_seeds;
mod uavs;
