//! KPIs of one placement from its sessions (docs/TRAFFIC.md §T6): SPEC.md 8's KPIs with a
//! session in place of a user — drop rates over the MC users' sessions, percentiles over
//! their served sessions' throughputs.

use super::slots::{Outcome, Session, FRAME};
use crate::kpi::{percentile, Kpis, PlacementKpis};
use crate::layout::{PerUav, REGIONS};
use crate::scenario::TDD_SLOT_S;

/// What a session counts as: None when it is too young to count (unfinished after less
/// than one 8-slot frame), `Some(None)` when dropped, else `Some(Some(throughput))` [Mbps]:
/// file / (slots from its arrival to its last bit, both counted) when finished, delivered
/// bits / slots since its arrival when unfinished at the end of `slots` slots.
pub fn throughput_mbps(s: &Session, slots: usize) -> Option<Option<f64>> {
    if s.dropped {
        return Some(None);
    }
    let (span, age_ok) = match s.end {
        Some(end) => (end - s.start + 1, true),
        None => {
            let age = slots as u32 - s.start;
            (age, age as usize >= FRAME.len())
        }
    };
    age_ok.then(|| Some(s.delivered_bits / (span as f64 * TDD_SLOT_S) / 1e6))
}

/// The six KPIs over the counted sessions `group` of one group of users, each a DL or UL
/// throughput of its session (`throughput_mbps`).
fn group_kpis(group: &[(u8, Option<f64>)]) -> Kpis {
    let mut k = [0.0; 6];
    for dir in 0..2u8 {
        let of_dir: Vec<Option<f64>> = (group.iter())
            .filter(|(d, _)| *d == dir)
            .map(|(_, t)| *t)
            .collect();
        let mut served: Vec<f64> = of_dir.iter().flatten().copied().collect();
        served.sort_by(f64::total_cmp);
        let d = dir as usize;
        k[d] = (of_dir.len() - served.len()) as f64 / of_dir.len().max(1) as f64;
        k[2 + d] = percentile(&served, 5.0);
        k[4 + d] = percentile(&served, 50.0);
    }
    Kpis::from_array(k)
}

/// The placement's KPIs from its simulation `out` (docs/TRAFFIC.md §T6): over the sessions
/// of MC users (`region[u]` > 0), of each region, and the mean over all counted sessions
/// (dropped ones as 0); each UAV's backhaul as the bits it carried over the simulated time,
/// and its donor `donor` (the full-load association's).
pub fn session_kpis(region: &[u32], out: &Outcome, donor: PerUav<u32>) -> PlacementKpis {
    let counted: Vec<(u32, u8, Option<f64>)> = (out.sessions.iter())
        .filter_map(|s| throughput_mbps(s, out.slots).map(|t| (region[s.user as usize], s.dir, t)))
        .collect();
    let of = |keep: &dyn Fn(u32) -> bool| -> Vec<(u8, Option<f64>)> {
        (counted.iter())
            .filter(|(r, _, _)| keep(*r))
            .map(|&(_, d, t)| (d, t))
            .collect()
    };
    let mean = |dir: u8| {
        let all: Vec<f64> = (counted.iter())
            .filter(|(_, d, _)| *d == dir)
            .map(|(_, _, t)| t.unwrap_or(0.0))
            .collect();
        all.iter().sum::<f64>() / all.len().max(1) as f64
    };
    let seconds = out.slots as f64 * TDD_SLOT_S;
    let bh = |dir: usize| {
        PerUav::from_fn(out.backhaul_bits.len(), |m| {
            out.backhaul_bits[m][dir] / seconds / 1e6
        })
    };
    PlacementKpis {
        mc: group_kpis(&of(&|r| r > 0)),
        region: std::array::from_fn::<_, REGIONS, _>(|i| group_kpis(&of(&|r| r == i as u32 + 1))),
        bh_dl: bh(0),
        bh_ul: bh(1),
        donor,
        mean_dl_all: mean(0),
        mean_ul_all: mean(1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session(start: u32, end: Option<u32>, delivered_bits: f64, dropped: bool) -> Session {
        Session {
            user: 0,
            dir: 0,
            start,
            end,
            delivered_bits,
            dropped,
        }
    }

    #[test]
    fn finished_unfinished_young_and_dropped_sessions_count_as_the_rule_says() {
        // Finished in slots 2..=5: 4 slots = 2 ms; 4000 bits → 2 Mbps.
        assert_eq!(
            throughput_mbps(&session(2, Some(5), 4000.0, false), 100),
            Some(Some(2.0))
        );
        // Unfinished, 8 slots old at the end (4 ms): 1000 bits → 0.25 Mbps.
        assert_eq!(
            throughput_mbps(&session(92, None, 1000.0, false), 100),
            Some(Some(0.25))
        );
        // Unfinished after 7 slots: not counted.
        assert_eq!(
            throughput_mbps(&session(93, None, 1000.0, false), 100),
            None
        );
        assert_eq!(
            throughput_mbps(&session(3, Some(3), 0.0, true), 100),
            Some(None)
        );
    }

    #[test]
    fn session_kpis_take_drops_and_percentiles_over_mc_sessions() {
        // Users 0, 1 in R1, user 2 outside the MC area; 8 slots (4 ms).
        let s = |user, dir, delivered_bits: f64, dropped: bool| Session {
            user,
            dir,
            start: 0,
            end: (!dropped).then_some(7),
            delivered_bits,
            dropped,
        };
        let out = Outcome {
            sessions: vec![
                s(0, 0, 4000.0, false),
                s(1, 0, 8000.0, false),
                s(1, 1, 0.0, true),
                s(2, 0, 40000.0, false),
            ],
            backhaul_bits: vec![[4000.0, 0.0]],
            slots: 8,
        };
        let k = session_kpis(&[1, 1, 0], &out, PerUav::from_fn(1, |_| 7));
        assert_eq!((k.mc.dl_p50, k.mc.drop_dl, k.mc.drop_ul), (1.5, 0.0, 1.0));
        assert_eq!(k.region[0], k.mc);
        assert_eq!(k.region[1], Kpis::default());
        assert_eq!(
            (k.mean_dl_all, k.mean_ul_all),
            ((1.0 + 2.0 + 10.0) / 3.0, 0.0)
        );
        assert_eq!(&k.bh_dl[..], &[1.0]);
    }
}
