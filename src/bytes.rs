//! Sizes in bytes: their text for messages, and the fallible reservation of large arrays
//! (an allocation the machine refuses is an `Error::OutOfMemory`, not an abort).

use crate::error::{Error, Result};

/// `b` bytes in binary units, three significant digits: "1.50 GiB".
pub fn human(b: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.3} {}", UNITS[u])
            .replace(".000 ", " ")
            .to_string()
    }
}

/// An empty vector with room for exactly `n` values, or `Error::OutOfMemory` naming `what`
/// when the allocator refuses: the large allocations go through here so that an estimate
/// that was too low ends in an error, not an abort.
pub fn try_vec<T>(n: usize, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| Error::OutOfMemory {
        what: what.into(),
        size: human(n.saturating_mul(size_of::<T>()) as u64),
    })?;
    Ok(v)
}

/// `n` copies of `x` through `try_vec`.
pub fn try_filled<T: Clone>(n: usize, x: T, what: &str) -> Result<Vec<T>> {
    let mut v = try_vec(n, what)?;
    v.resize(n, x);
    Ok(v)
}
