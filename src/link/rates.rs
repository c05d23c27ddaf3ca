//! Rates (SPEC.md 7): spectral efficiency (eq. 7, or truncated Shannon), each UAV's
//! backhaul (its DL1/UL1 SINR and rate, the bottleneck of its users), and every user's DL
//! and UL rate [Mbps] with the drops. A macro user adds its backhaul- and access-slot shares;
//! a UAV user gets min(access, backhaul per user).

use super::cells::{Load, Silent};
use super::scratch::Scratch;
use super::sinr::dl1_cached;
use super::ul::UlInterference;
use crate::kpi::DROPPED;
use crate::layout::{MAX_MACRO, MAX_UAVS, SECTORS};
use crate::log2::log2_1p;
use crate::phase::gains::{LinkConsts, PhaseGains};

/// Spectral efficiency [bit/s/Hz] (eq. 7, or TR 36.942 A.2 truncated); `dir` 0 = DL, 1 = UL.
#[inline]
pub fn spectral_efficiency(k: &LinkConsts, sinr: f64, dir: usize) -> f64 {
    truncate(k, sinr, log2_1p(sinr), dir)
}

/// The rate model applied to `shannon` = log2(1 + sinr) [bit/s/Hz].
#[inline]
fn truncate(k: &LinkConsts, sinr: f64, shannon: f64, dir: usize) -> f64 {
    if !k.truncated {
        return shannon;
    }
    if sinr < k.trunc_min_sinr[dir] {
        0.0
    } else {
        (k.trunc_att[dir] * shannon).min(k.trunc_max[dir])
    }
}

/// Backhaul of one UAV (SPEC.md 6-7).
#[derive(Debug, Clone, Copy, Default)]
pub struct Backhaul {
    /// DL1 / UL1 SINR [linear] (0 for a UAV without users).
    pub sinr_dl: f64,
    pub sinr_ul: f64,
    /// Backhaul rate [bit/s] (0 for a UAV without users).
    pub rate_dl: f64,
    pub rate_ul: f64,
}

/// DL1 and UL1 backhaul of UAV `m` at candidate `k` (SPEC.md 7).
#[inline(always)]
pub fn backhaul<const J: usize>(
    g: &PhaseGains,
    load: &Load<J>,
    ui: &UlInterference<J>,
    m: usize,
    k: usize,
) -> Backhaul {
    if load.b[m] == 0 {
        return Backhaul::default();
    }
    let kc = &g.consts;
    let d = g.donor[k] as usize;
    let s = kc.p_macro_mw * g.g_bh(k, d);
    let i: f64 = (0..g.n_macro())
        .filter(|j| *j != d && load.active_backhaul(*j))
        .map(|j| kc.p_macro_mw * g.g_bh(k, j))
        .sum();
    let sinr_dl = s / (i + kc.noise_mw);
    let share = load.b[m] as f64 / (load.n_macro[d] + load.b_donor[d]) as f64;
    let sinr_ul = g.p_bh_ul_mw[k] * g.g_bh(k, d) / (share * (ui.i1[d] + kc.noise_mw));
    let w = kc.bandwidth_hz;
    Backhaul {
        sinr_dl,
        sinr_ul,
        rate_dl: kc.tdd[0] * w * share * spectral_efficiency(kc, sinr_dl, 0),
        rate_ul: kc.tdd[2] * w * share * spectral_efficiency(kc, sinr_ul, 1),
    }
}

/// DL and UL rate of a macro user [Mbps] from its cell's shares in the backhaul and access
/// slots, its four SINRs and their log2(1 + SINR), `DROPPED` when dropped (SPEC.md 7).
#[inline(always)]
pub fn macro_user_rates(
    kc: &LinkConsts,
    share: [f64; 2],
    sinr: [f64; 4],
    shannon: [f64; 4],
) -> [f64; 2] {
    let w = kc.bandwidth_hz / 1e6;
    let se = |slot: usize, dir: usize| truncate(kc, sinr[slot], shannon[slot], dir);
    let dl = w * (kc.tdd[0] * share[0] * se(0, 0) + kc.tdd[1] * share[1] * se(1, 0));
    let ul = w * (kc.tdd[2] * share[0] * se(2, 1) + kc.tdd[3] * share[1] * se(3, 1));
    [
        if sinr[0].min(sinr[1]) >= kc.drop_sinr {
            dl
        } else {
            DROPPED
        },
        if sinr[2].min(sinr[3]) >= kc.drop_sinr {
            ul
        } else {
            DROPPED
        },
    ]
}

/// What a user's rate on one UAV cell depends on besides its own SINRs (SPEC.md 7).
#[derive(Debug, Clone, Copy, Default)]
pub struct UavAccess {
    /// Band per unit of spectral efficiency, W · 1/n(m, s) [Mbps per bit/s/Hz].
    pub band_mbps: f64,
    /// DL and UL backhaul rate per user of the UAV, rate / b_m [Mbps], or `DROPPED` where
    /// the UAV's backhaul SINR is below Υmin (which drops all its users): one number per
    /// direction for the rate pass to look up, not two.
    pub per_user_mbps: [f64; 2],
}

impl UavAccess {
    /// `per_user_mbps` of a UAV whose backhaul gives `rate` [bit/s] at `sinr` [linear] to
    /// each of its `b` users.
    #[inline(always)]
    pub fn per_user(kc: &LinkConsts, rate: f64, sinr: f64, b: u32) -> f64 {
        if sinr >= kc.drop_sinr {
            rate / (1e6 * b.max(1) as f64)
        } else {
            DROPPED
        }
    }
}

/// DL and UL rate of a user on a UAV cell [Mbps] from its access SINRs and their log2(1 +
/// SINR): min(access, backhaul per user), `DROPPED` when the access or the backhaul SINR is
/// below Υmin (SPEC.md 7; the backhaul's drop is `per_user_mbps`, below every rate).
#[inline(always)]
pub fn uav_user_rates(
    kc: &LinkConsts,
    a: &UavAccess,
    sinr: [f64; 2],
    shannon: [f64; 2],
) -> [f64; 2] {
    let rate = |dir: usize, slot: usize| {
        let se = truncate(kc, sinr[dir], shannon[dir], dir);
        if sinr[dir] >= kc.drop_sinr {
            (kc.tdd[slot] * a.band_mbps * se).min(a.per_user_mbps[dir])
        } else {
            DROPPED
        }
    };
    [rate(0, 1), rate(1, 3)]
}

/// Every user's DL and UL rate into `sc.rate` [Mbps]: both formulas for everyone and the
/// serving cell's kept, branch-free so that it vectorises.
#[inline(always)]
pub(super) fn user_rates<const J: usize>(
    g: &PhaseGains,
    q: &Silent<J>,
    load: &Load<J>,
    bh: &[Backhaul; MAX_UAVS],
    sc: &mut Scratch,
) {
    let (n, nc, kc) = (g.n_users, g.n_macro() as u32, &g.consts);
    // Per UAV cell, as plain arrays the loop can gather from (cells without users get
    // finite values nobody reads).
    let band: [f64; J] = std::array::from_fn(|j| kc.bandwidth_hz / 1e6 * load.share_uav[j]);
    let cap =
        |j: usize, rate: f64, sinr: f64| UavAccess::per_user(kc, rate, sinr, load.b[j / SECTORS]);
    let cap_dl: [f64; J] = std::array::from_fn(|j| {
        let b = &bh[j / SECTORS];
        cap(j, b.rate_dl, b.sinr_dl)
    });
    let cap_ul: [f64; J] = std::array::from_fn(|j| {
        let b = &bh[j / SECTORS];
        cap(j, b.rate_ul, b.sinr_ul)
    });
    let macro_shares = (&load.share_bh, &load.share_acc);
    let uav = (&band, &cap_dl, &cap_ul);
    sc.rate.resize(2 * n, 0.0);
    let (dl, ul) = sc.rate.split_at_mut(n);
    let mut sinr: [&[f64]; 4] = std::array::from_fn(|slot| &sc.sinr[slot * n..][..n]);
    let mut shannon: [&[f64]; 4] = std::array::from_fn(|slot| &sc.shannon[slot * n..][..n]);
    if dl1_cached(g, q) {
        (sinr[0], shannon[0]) = (&g.sinr_dl1_macro, &g.shannon_dl1_macro);
    }
    rate_rows(
        kc,
        nc,
        macro_shares,
        uav,
        (sinr, shannon),
        (&g.best_macro, &sc.assoc.now.cell),
        dl,
        ul,
    );
}

/// Per UAV cell: band per unit of efficiency, DL and UL backhaul per user (see
/// `UavAccess`).
type UavCells<'a, const J: usize> = (&'a [f64; J], &'a [f64; J], &'a [f64; J]);

/// The rate rows of `user_rates` from the macro cells' shares (backhaul, access slots), the
/// UAV cells' tables, the [slot][u] SINR and log2 rows and each user's best macro and
/// serving cell; parameters of their own for the reason `sinr::sinr_rows` gives.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[inline(always)]
fn rate_rows<const J: usize>(
    kc: &LinkConsts,
    nc: u32,
    (share_bh, share_acc): (&[f64; MAX_MACRO], &[f64; MAX_MACRO]),
    (band, cap_dl, cap_ul): UavCells<J>,
    (sinr, shannon): ([&[f64]; 4], [&[f64]; 4]),
    (best, cell): (&[u32], &[u32]),
    dl: &mut [f64],
    ul: &mut [f64],
) {
    let n = dl.len();
    let (ul, best, cell) = (&mut ul[..n], &best[..n], &cell[..n]);
    let (sinr, shannon) = (sinr.map(|r| &r[..n]), shannon.map(|r| &r[..n]));
    for u in 0..n {
        let b = (best[u] as usize).min(MAX_MACRO - 1);
        let x = [sinr[0][u], sinr[1][u], sinr[2][u], sinr[3][u]];
        let y = [shannon[0][u], shannon[1][u], shannon[2][u], shannon[3][u]];
        let on_macro = macro_user_rates(kc, [share_bh[b], share_acc[b]], x, y);
        // A UAV user's SINRs sit in the DL2 and UL2 rows (`sinr::user_sinrs`).
        let j = (cell[u].wrapping_sub(nc) as usize).min(J - 1);
        let a = UavAccess {
            band_mbps: band[j],
            per_user_mbps: [cap_dl[j], cap_ul[j]],
        };
        let on_uav = uav_user_rates(kc, &a, [x[1], x[3]], [y[1], y[3]]);
        [dl[u], ul[u]] = if cell[u] >= nc { on_uav } else { on_macro };
    }
}
