//! The integration tests that need no GPU adapter: real CLI runs in temp dirs, the README's
//! examples as printed, hand-computed golden cases, bad and hostile inputs, out-of-range
//! scenario values. The GPU backend's tests (shaders, parity) are the `gpu` test binary
//! (tests/gpu/). Every module shares `util` and imports no other.

mod aerial;
mod cli;
mod degenerate;
mod design;
mod fuzz_corpus;
mod golden;
mod heights;
mod hostile;
mod limits;
mod presets;
mod properties;
mod ranges;
mod readme;
mod reproduce;
mod study;
mod tables;
mod traffic;
mod traffic_seeds;
mod uavs;
mod util;
