//! `#[repr(C)]` Pod structs shared with the shaders (owned by the GPU work).
