//! Session arrivals of the dynamic traffic model (docs/TRAFFIC.md §T2): one sequence per
//! phase, drawn from the scenario's seed before any placement is seen, so that every
//! placement of the phase meets the same users at the same slots (common random numbers).

use rand::Rng;

use crate::rng::stream;
use crate::scenario::{Scenario, Traffic};

/// What the dynamic model of one phase needs besides the gains: the slots, the file sizes
/// and the arrival sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseTraffic {
    /// Slots simulated per placement (`Traffic::slots`).
    pub slots: usize,
    /// DL and UL file of every arrival [bit].
    pub file_bits: [f64; 2],
    /// Every arrival as (slot, user), ascending by slot, then by user.
    pub arrivals: Vec<(u32, u32)>,
}

impl PhaseTraffic {
    /// The phase's `traffic.seeds` arrival sequences (docs/TRAFFIC.md §T9): sequence i from
    /// stream `arrival_stream` + i, so the first is the one-sequence table's; empty for full
    /// buffer.
    pub fn sequences(s: &Scenario, phase: usize, n_users: usize) -> Vec<Self> {
        let t = &s.traffic;
        if !t.is_dynamic() {
            return Vec::new();
        }
        (0..t.seeds)
            .map(|i| PhaseTraffic {
                slots: t.slots(),
                file_bits: [t.file_dl_bytes, t.file_ul_bytes].map(|b| 8.0 * b as f64),
                arrivals: draw_arrivals(t, s.seed, phase, t.arrival_stream + i, n_users),
            })
            .collect()
    }
}

/// The arrivals of one phase (docs/TRAFFIC.md §T2): user by user, a Bernoulli process over
/// the slots with probability p = 1 − e^(−λT/N) per slot (`Traffic::arrival_probability`),
/// drawn by geometric gaps from the named stream `arrivals` of `seed` with words (phase,
/// `stream_no`); then sorted by (slot, user).
pub fn draw_arrivals(
    t: &Traffic,
    seed: u64,
    phase: usize,
    stream_no: u64,
    n_users: usize,
) -> Vec<(u32, u32)> {
    let p = t.arrival_probability(n_users);
    let slots = t.slots() as u64;
    let mut rng = stream(seed, "arrivals", &[phase as u64, stream_no]);
    let mut out = Vec::new();
    for u in 0..n_users as u32 {
        let mut k = geometric_gap(&mut rng, p);
        while k < slots {
            out.push((k as u32, u));
            k = k
                .saturating_add(1)
                .saturating_add(geometric_gap(&mut rng, p));
        }
    }
    out.sort_unstable();
    out
}

/// Slots without an arrival before the next one, for arrival probability `p` per slot:
/// ⌊ln U / ln(1 − p)⌋ with U uniform in (0, 1] (0 when p = 1; u64::MAX when p = 0).
fn geometric_gap(rng: &mut impl Rng, p: f64) -> u64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let g = (u.ln() / (-p).ln_1p()).floor();
    if g.is_nan() || g >= u64::MAX as f64 {
        u64::MAX
    } else {
        g.max(0.0) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dynamic(rate: f64, duration_s: f64) -> Traffic {
        Traffic {
            model: crate::scenario::TrafficModel::Dynamic,
            arrival_rate_per_s: rate,
            duration_s,
            ..Traffic::default()
        }
    }

    #[test]
    fn the_arrival_count_follows_the_rate() {
        // The paper's 270 arrivals/s over 500 users for 2 s: 540 expected; over 20 streams
        // the mean is within a few standard errors (√540/√20 ≈ 5.2).
        let t = dynamic(270.0, 2.0);
        assert_eq!(t.slots(), 4000);
        let n: usize = (0..20)
            .map(|i| {
                let t = Traffic {
                    arrival_stream: i,
                    ..t.clone()
                };
                draw_arrivals(&t, 1, 0, t.arrival_stream, 500).len()
            })
            .sum();
        let mean = n as f64 / 20.0;
        assert!((mean - 540.0).abs() < 25.0, "{mean}");
    }

    #[test]
    fn arrivals_are_sorted_inside_the_slots_and_depend_on_seed_phase_and_stream() {
        let t = dynamic(270.0, 2.0);
        let a = draw_arrivals(&t, 1, 0, t.arrival_stream, 500);
        assert!(a.windows(2).all(|w| w[0] < w[1]));
        assert!(a.iter().all(|&(k, u)| (k as usize) < t.slots() && u < 500));
        assert_eq!(a, draw_arrivals(&t, 1, 0, t.arrival_stream, 500));
        assert_ne!(a, draw_arrivals(&t, 2, 0, 0, 500));
        assert_ne!(a, draw_arrivals(&t, 1, 1, 0, 500));
        let other = Traffic {
            arrival_stream: 1,
            ..t.clone()
        };
        assert_ne!(a, draw_arrivals(&other, 1, 0, other.arrival_stream, 500));
    }

    #[test]
    fn an_unbounded_rate_brings_every_user_in_every_slot() {
        let t = dynamic(1e12, 0.004);
        let a = draw_arrivals(&t, 1, 0, 0, 7);
        assert_eq!(a.len(), 7 * 8);
    }
}
