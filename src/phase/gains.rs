//! The gains of one phase (SPEC.md 4-7): everything between users, macro cells and UAV
//! candidates that does not depend on the placement.
//!
//! Layout: flat row-major slices, identical for the CPU path and the GPU buffers
//! (`backend::gpu` casts them to f32). Index names: `u` user, `c` macro cell (position in
//! `macro_ids`), `k` global UAV candidate (UAV1's first), `s` UAV sector.

use glam::DVec3;
use rayon::prelude::*;

use crate::antenna::{sector_gain_dbi, Sector};
use crate::bytes::{try_filled, try_vec};
use crate::error::Result;
use crate::layout::{macro_cells, SECTORS, SITES};
use crate::mobility::{McGroups, User};
use crate::placement::{Candidate, Placements};
use crate::propagation::{link_loss, shadow_sigma_db, shadow_sigmas_db, LinkKind, PathModel};
use crate::rng::{standard_normal, stream};
use crate::scenario::{RateModel, Scenario};

/// dBm → mW.
pub fn dbm_to_mw(dbm: f64) -> f64 {
    10f64.powf(dbm / 10.0)
}

/// dB → linear.
pub fn db_to_lin(db: f64) -> f64 {
    10f64.powf(db / 10.0)
}

/// Scalars of the link model (SPEC.md 6-7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkConsts {
    /// Macro / UAV sector transmit power [mW].
    pub p_macro_mw: f64,
    pub p_uav_mw: f64,
    /// Range-expansion bias of UAV cells [linear].
    pub bias: f64,
    /// Noise over the full band [mW].
    pub noise_mw: f64,
    /// Υmin [linear].
    pub drop_sinr: f64,
    /// Time fractions DL1, DL2, UL1, UL2 [-].
    pub tdd: [f64; 4],
    /// W [Hz].
    pub bandwidth_hz: f64,
    /// Rate model: 0 Shannon, 1 truncated.
    pub truncated: bool,
    /// Truncated Shannon (DL, UL): attenuation [-], SINR floor [linear], cap [bit/s/Hz].
    pub trunc_att: [f64; 2],
    pub trunc_min_sinr: [f64; 2],
    pub trunc_max: [f64; 2],
}

impl LinkConsts {
    /// The constants of a scenario.
    pub fn new(s: &Scenario) -> Self {
        let noise_dbm = s.layout.noise_psd_dbm_hz
            + 10.0 * s.layout.bandwidth_hz.log10()
            + s.layout.noise_figure_db;
        LinkConsts {
            p_macro_mw: dbm_to_mw(s.macro_bs.power_dbm),
            p_uav_mw: dbm_to_mw(s.uav.power_dbm),
            bias: db_to_lin(s.uav.range_expansion_bias_db),
            noise_mw: dbm_to_mw(noise_dbm),
            drop_sinr: db_to_lin(s.link.drop_threshold_db),
            tdd: [s.tdd.dl1, s.tdd.dl2, s.tdd.ul1, s.tdd.ul2],
            bandwidth_hz: s.layout.bandwidth_hz,
            truncated: s.link.rate == RateModel::Truncated,
            trunc_att: s.link.truncated_attenuation,
            trunc_min_sinr: s.link.truncated_sinr_min_db.map(db_to_lin),
            trunc_max: s.link.truncated_max_bps_hz,
        }
    }
}

/// Width of a user's row of macro gains in `PhaseGains::g_um`: the most macro cells
/// (SITES · SECTORS = 21) rounded up to whole AVX-512 vectors.
pub const MACRO_ROW: usize = 24;
/// Width of a user's row of one candidate's sector gains in `PhaseGains::g_ua`.
pub const UAV_ROW: usize = 4;
const _: () = assert!(MACRO_ROW >= SITES * SECTORS && UAV_ROW >= SECTORS);

/// Everything of a phase that does not depend on the placement.
#[derive(Debug, Clone)]
pub struct PhaseGains {
    pub n_users: usize,
    /// Global id (site·3 + sector) of each macro cell on air.
    pub macro_ids: Vec<u32>,
    /// Number of UAV candidates, all UAVs together (0 for the reference cases).
    pub n_cand: usize,
    /// Candidates of each UAV, UAV1 first (they sum to `n_cand`; empty for the reference
    /// cases): which pairs of candidates can share a placement (`cand_sums::PairIndex`).
    pub uav_counts: Vec<usize>,
    pub consts: LinkConsts,
    /// [u] MC region (0 = not MC).
    pub region: Vec<u32>,
    /// The MC users by region, what the KPIs read.
    pub mc: McGroups,
    /// [u] strongest macro cell (the user's cell when it does not attach to a UAV).
    pub best_macro: Vec<u32>,
    /// [c] number of users whose best macro is c, the loads before any UAV takes users.
    /// Derived by `derive_user_rows`.
    pub n_best_macro: Vec<u32>,
    /// [u] RSRP of the best macro [mW].
    pub rsrp_macro_mw: Vec<f64>,
    /// [u] channel gain to the best macro, g_mu(best_macro, u) as a row [linear].
    pub g_best_macro: Vec<f64>,
    /// [u] DL1 SINR on the best macro with every macro cell on air [linear], and its
    /// log2(1 + SINR) [bit/s/Hz]: a macro user's DL1 in every placement that leaves no macro
    /// cell silent in the backhaul slots (nearly all of them).
    pub sinr_dl1_macro: Vec<f64>,
    pub shannon_dl1_macro: Vec<f64>,
    /// [u] DL power received from every other macro cell, all on air [mW].
    pub dl_other_macro_mw: Vec<f64>,
    /// [u] UL transmit power towards the best macro [mW].
    pub p_ul_macro_mw: Vec<f64>,
    /// [c][u] macro cell ↔ user channel gain [linear].
    pub g_mu: Vec<f64>,
    /// [u][c] the same gains transposed, each user's row zero-padded to `MACRO_ROW` cells:
    /// a fixed width the per-user loops over cells vectorise without a remainder [linear].
    /// Derived from `g_mu` by `derive_user_rows`.
    pub g_um: Vec<f64>,
    /// [c] UL power received at macro c from all users whose best macro is another cell, at
    /// their macro UL power [mW].
    pub ul_macro_users_mw: Vec<f64>,
    /// [k][s][u] UAV sector ↔ user channel gain [linear].
    pub g_au: Vec<f64>,
    /// [u][k][s] the same gains by user, each candidate's three sectors padded to
    /// `UAV_ROW`: the per-UAV-user loops read a placement's nine gains from three short
    /// rows [linear]. Derived from `g_au` by `derive_user_rows`.
    pub g_ua: Vec<f64>,
    /// [k][u] the gain of the best sector, g_au(k, best_sector, u), as a row [linear].
    /// Derived by `derive_user_rows`.
    pub g_best_sector: Vec<f64>,
    /// [k][u] the UAV sector with the highest gain to the user.
    pub best_sector: Vec<u32>,
    /// [k][u] UL transmit power towards that sector [mW].
    pub p_ul_uav_mw: Vec<f64>,
    /// [k][u] RSRP of that sector with the range-expansion bias, what association compares
    /// [mW].
    pub rsrp_uav_mw: Vec<f64>,
    /// [k][s] UL power received at UAV sector (k, s) from every user at its macro UL power
    /// [mW] (the UL2 total that `link::ul_interference_per_user` corrects per placement).
    pub ul_sector_macro_mw: Vec<f64>,
    /// [k] donor macro cell (index into `macro_ids`).
    pub donor: Vec<u32>,
    /// [k] UL backhaul transmit power [mW].
    pub p_bh_ul_mw: Vec<f64>,
    /// [k][c] gain between the UAV's donor-facing sector and macro cell c [linear].
    pub g_bh: Vec<f64>,
}

/// One candidate's part of the `PhaseGains` rows named alike.
#[derive(Debug, Default)]
struct CandidateRows {
    g_au: Vec<f64>,
    best_sector: Vec<u32>,
    p_ul_uav_mw: Vec<f64>,
    rsrp_uav_mw: Vec<f64>,
    ul_sector_macro_mw: Vec<f64>,
    donor: u32,
    p_bh_ul_mw: f64,
    g_bh: Vec<f64>,
}

/// One link for `gain`: its ends, its kind and the ids its shadow-fading draw is keyed by.
struct Link {
    kind: LinkKind,
    a: DVec3,
    b: DVec3,
    phase: usize,
    ids: (usize, usize),
}

impl Link {
    /// The stream tag of the link's kind: the draws of existing scenarios stay where they
    /// were.
    fn tag(&self) -> u64 {
        match self.kind {
            LinkKind::Ground => 0,
            LinkKind::Access => 1,
            LinkKind::Backhaul => 2,
        }
    }

    /// Shadow fading of the link with LOS probability `p_los` [dB], 0 unless enabled
    /// (profile `38901`); its σ is the model's (SPEC.md 4.1).
    fn shadow_db(&self, s: &Scenario, model: &PathModel, p_los: f64) -> f64 {
        if !s.propagation.shadow_fading {
            return 0.0;
        }
        let (id_a, id_b) = self.ids;
        let key = [self.phase as u64, self.tag(), id_a as u64, id_b as u64];
        let mut rng = stream(s.seed, "shadow", &key);
        let scenario = (s.propagation.sigma_los_db, s.propagation.sigma_nlos_db);
        let (los, nlos) = shadow_sigmas_db(model, self.kind, self.a, self.b, scenario);
        shadow_sigma_db(p_los, los, nlos) * standard_normal(&mut rng)
    }
}

/// Channel gain between a BS sector and a 0 dBi end, or between two sectors (`rx_gain_dbi`)
/// [linear]: 10^((G_tx + G_rx - PL - SF)/10) (SPEC.md 5).
fn gain(s: &Scenario, tx_gain_dbi: f64, rx_gain_dbi: f64, link: Link) -> f64 {
    let model = PathModel::new(s);
    let l = link_loss(&model, link.kind, link.a, link.b);
    let sf = link.shadow_db(s, &model, l.p_los);
    db_to_lin(tx_gain_dbi + rx_gain_dbi - l.pl_db - sf)
}

/// UL power control P = min(P_max, P0 + α·CL), CL the coupling loss of gain `g` [mW].
pub fn ul_power_mw(s: &Scenario, p_max_dbm: f64, g: f64) -> f64 {
    let cl_db = -10.0 * g.log10();
    dbm_to_mw(p_max_dbm.min(s.power_control.p0_dbm + s.power_control.alpha * cl_db))
}

/// Candidates whose rows are built in parallel at a time: their rows are moved into the
/// phase's arrays before the next ones are built, so the copy in flight stays small.
const CANDIDATE_CHUNK: usize = 512;

impl PhaseGains {
    /// `try_new` for gains that fit (tests and small cases): panics where it would fail.
    pub fn new(
        s: &Scenario,
        phase: usize,
        users: &[User],
        centre_on: bool,
        placements: Option<&Placements>,
    ) -> Self {
        Self::try_new(s, phase, users, centre_on, placements).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The gains of `users` with the macro cells on air (`centre_on` for the "7 macro" case)
    /// and, if given, the UAV candidates of `placements`. The per-candidate arrays are
    /// reserved at their final sizes first: an allocation refused by the machine is an
    /// `Error::OutOfMemory`, not an abort.
    pub fn try_new(
        s: &Scenario,
        phase: usize,
        users: &[User],
        centre_on: bool,
        placements: Option<&Placements>,
    ) -> Result<Self> {
        let mech = s.mechanical_tilt();
        let cells = macro_cells(s, centre_on);
        let n_users = users.len();
        let mut g_mu = Vec::with_capacity(cells.len() * n_users);
        for c in &cells {
            let sector = Sector {
                azimuth_deg: c.azimuth_deg,
                downtilt_deg: s.macro_bs.downtilt_deg,
            };
            for u in users {
                let tx = sector_gain_dbi(&s.antenna, sector, c.pos, u.pos, mech);
                let link = Link {
                    kind: LinkKind::Ground,
                    a: c.pos,
                    b: u.pos,
                    phase,
                    ids: (c.site, u.id),
                };
                g_mu.push(gain(s, tx, 0.0, link));
            }
        }
        let cands = placements.map(Placements::all).unwrap_or_default();
        let region: Vec<u32> = users.iter().map(|u| u.region).collect();
        let mut g = PhaseGains {
            n_users,
            macro_ids: cells.iter().map(|c| c.id).collect(),
            n_cand: cands.len(),
            uav_counts: placements.map_or(Vec::new(), |p| p.counts().to_vec()),
            consts: LinkConsts::new(s),
            mc: McGroups::new(&region),
            region,
            best_macro: Vec::new(),
            n_best_macro: Vec::new(),
            rsrp_macro_mw: Vec::new(),
            g_best_macro: Vec::new(),
            sinr_dl1_macro: Vec::new(),
            shannon_dl1_macro: Vec::new(),
            dl_other_macro_mw: Vec::new(),
            p_ul_macro_mw: Vec::new(),
            g_um: Vec::new(),
            g_mu,
            ul_macro_users_mw: Vec::new(),
            g_au: Vec::new(),
            g_ua: Vec::new(),
            g_best_sector: Vec::new(),
            best_sector: Vec::new(),
            p_ul_uav_mw: Vec::new(),
            rsrp_uav_mw: Vec::new(),
            ul_sector_macro_mw: Vec::new(),
            donor: Vec::new(),
            p_bh_ul_mw: Vec::new(),
            g_bh: Vec::new(),
        };
        g.fill_macro_users(s);
        g.reserve_candidates()?;
        for first in (0..cands.len()).step_by(CANDIDATE_CHUNK) {
            let ks = first..(first + CANDIDATE_CHUNK).min(cands.len());
            let rows: Vec<CandidateRows> = ks
                .into_par_iter()
                .map(|k| g.candidate_rows(s, phase, k, &cands[k], users, &cells, mech))
                .collect();
            for r in rows {
                g.push_candidate(r);
            }
        }
        g.try_derive_user_rows()?;
        Ok(g)
    }

    /// Reserves the per-candidate arrays at their final sizes.
    fn reserve_candidates(&mut self) -> Result<()> {
        let (nk, n, nc) = (self.n_cand, self.n_users, self.n_macro());
        let what = "the phase's UAV gains (candidates × users)";
        self.g_au = try_vec(nk * SECTORS * n, what)?;
        self.best_sector = try_vec(nk * n, what)?;
        self.p_ul_uav_mw = try_vec(nk * n, what)?;
        self.rsrp_uav_mw = try_vec(nk * n, what)?;
        self.ul_sector_macro_mw = try_vec(nk * SECTORS, what)?;
        self.donor = try_vec(nk, what)?;
        self.p_bh_ul_mw = try_vec(nk, what)?;
        self.g_bh = try_vec(nk * nc, what)?;
        Ok(())
    }

    /// `try_derive_user_rows` for gains built by hand: panics where it would fail.
    pub fn derive_user_rows(&mut self) {
        self.try_derive_user_rows()
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Fills the by-user copies `g_um` and `g_ua` from `g_mu` and `g_au`, `n_best_macro` and
    /// `g_best_sector`.
    pub fn try_derive_user_rows(&mut self) -> Result<()> {
        let (n, nc) = (self.n_users, self.n_macro());
        assert!(nc <= MACRO_ROW, "{nc} macro cells exceed MACRO_ROW");
        self.g_um = try_filled(n * MACRO_ROW, 0.0, "the users' macro gains")?;
        for (c, row) in self.g_mu.chunks_exact(n.max(1)).enumerate().take(nc) {
            for (u, g) in row.iter().enumerate() {
                self.g_um[u * MACRO_ROW + c] = *g;
            }
        }
        let (nk, g_au) = (self.n_cand, &self.g_au);
        let what = "the phase's UAV gains by user (users × candidates)";
        self.g_ua = try_filled(n * nk * UAV_ROW, 0.0, what)?;
        if nk > 0 {
            // A user's row per task: the writes stay in one row, the reads stride.
            let rows = self.g_ua.par_chunks_mut(nk * UAV_ROW).enumerate();
            rows.for_each(|(u, row)| {
                for (k, gains) in row.chunks_exact_mut(UAV_ROW).enumerate() {
                    for (sec, g) in gains[..SECTORS].iter_mut().enumerate() {
                        *g = g_au[(k * SECTORS + sec) * n + u];
                    }
                }
            });
        }
        self.n_best_macro = vec![0; nc];
        for &b in &self.best_macro {
            self.n_best_macro[b as usize] += 1;
        }
        let mut best = try_vec(self.n_cand * n, "the best sectors' gains")?;
        best.extend(
            (0..self.n_cand * n).map(|ku| self.g_au(ku / n, self.best_sector[ku] as usize, ku % n)),
        );
        self.g_best_sector = best;
        Ok(())
    }

    /// Number of macro cells on air.
    pub fn n_macro(&self) -> usize {
        self.macro_ids.len()
    }

    /// g_mu of macro `c` and user `u`.
    #[inline]
    pub fn g_mu(&self, c: usize, u: usize) -> f64 {
        self.g_mu[c * self.n_users + u]
    }

    /// g_au of candidate `k`, sector `s`, user `u`.
    #[inline]
    pub fn g_au(&self, k: usize, s: usize, u: usize) -> f64 {
        self.g_au[(k * SECTORS + s) * self.n_users + u]
    }

    /// The [k][s] gains of every candidate to user `u` (`UAV_ROW` per candidate, the
    /// padding 0).
    #[inline(always)]
    pub fn g_ua_user(&self, u: usize) -> &[f64] {
        let len = self.n_cand * UAV_ROW;
        &self.g_ua[u * len..(u + 1) * len]
    }

    /// The [s] gains of candidate `k` to user `u` (`UAV_ROW` long, the padding 0).
    #[inline(always)]
    pub fn g_ua_row(&self, u: usize, k: usize) -> &[f64; UAV_ROW] {
        self.g_ua_user(u)[k * UAV_ROW..][..UAV_ROW]
            .try_into()
            .unwrap()
    }

    /// g_bh of candidate `k` and macro `c`.
    #[inline]
    pub fn g_bh(&self, k: usize, c: usize) -> f64 {
        self.g_bh[k * self.n_macro() + c]
    }

    fn fill_macro_users(&mut self, s: &Scenario) {
        let (n, nc, pm) = (self.n_users, self.n_macro(), self.consts.p_macro_mw);
        for u in 0..n {
            let mut best = 0;
            for c in 1..nc {
                if self.g_mu(c, u) > self.g_mu(best, u) {
                    best = c;
                }
            }
            let other: f64 = (0..nc)
                .filter(|c| *c != best)
                .map(|c| pm * self.g_mu(c, u))
                .sum();
            self.best_macro.push(best as u32);
            self.rsrp_macro_mw.push(pm * self.g_mu(best, u));
            self.g_best_macro.push(self.g_mu(best, u));
            self.dl_other_macro_mw.push(other);
            let sinr = pm * self.g_mu(best, u) / (other + self.consts.noise_mw);
            self.sinr_dl1_macro.push(sinr);
            self.shannon_dl1_macro.push(crate::log2::log2_1p(sinr));
            self.p_ul_macro_mw
                .push(ul_power_mw(s, s.users.max_power_dbm, self.g_mu(best, u)));
        }
        self.ul_macro_users_mw = (0..nc)
            .map(|v| {
                (0..n)
                    .filter(|u| self.best_macro[*u] as usize != v)
                    .map(|u| self.p_ul_macro_mw[u] * self.g_mu(v, u))
                    .sum()
            })
            .collect();
    }

    /// Appends candidate k's rows (see `CandidateRows`).
    fn push_candidate(&mut self, r: CandidateRows) {
        self.g_au.extend(r.g_au);
        self.best_sector.extend(r.best_sector);
        self.p_ul_uav_mw.extend(r.p_ul_uav_mw);
        self.rsrp_uav_mw.extend(r.rsrp_uav_mw);
        self.ul_sector_macro_mw.extend(r.ul_sector_macro_mw);
        self.donor.push(r.donor);
        self.p_bh_ul_mw.push(r.p_bh_ul_mw);
        self.g_bh.extend(r.g_bh);
    }

    /// Candidate k's rows at `pos`: its sectors' gains to every user, each user's best
    /// sector, UL power and biased RSRP, its sectors' UL totals at macro power, and its
    /// donor and backhaul. Needs only the macro users' rows, so candidates run in parallel.
    #[allow(clippy::too_many_arguments)]
    fn candidate_rows(
        &self,
        s: &Scenario,
        phase: usize,
        k: usize,
        cand: &Candidate,
        users: &[User],
        cells: &[crate::layout::MacroCell],
        mech: bool,
    ) -> CandidateRows {
        let pos = cand.pos;
        // The candidate's own downtilt (`uav.downtilt_deg` where its UAV has no tilt axis).
        let sectors: Vec<Sector> = s
            .layout
            .sector_azimuths_deg
            .iter()
            .map(|az| Sector {
                azimuth_deg: *az,
                downtilt_deg: cand.tilt_deg,
            })
            .collect();
        let mut g_au = Vec::with_capacity(SECTORS * users.len());
        for sec in &sectors {
            for u in users {
                let tx = sector_gain_dbi(&s.antenna, *sec, pos, u.pos, mech);
                let link = Link {
                    kind: LinkKind::Access,
                    a: pos,
                    b: u.pos,
                    phase,
                    ids: (k, u.id),
                };
                g_au.push(gain(s, tx, 0.0, link));
            }
        }
        let n = self.n_users;
        let mut r = CandidateRows::default();
        for u in 0..n {
            let gs = |sec: usize| g_au[sec * n + u];
            let best = (1..SECTORS).fold(0, |b, sec| if gs(sec) > gs(b) { sec } else { b });
            r.best_sector.push(best as u32);
            r.p_ul_uav_mw
                .push(ul_power_mw(s, s.users.max_power_dbm, gs(best)));
            r.rsrp_uav_mw
                .push(self.consts.p_uav_mw * self.consts.bias * gs(best));
        }
        for sec in 0..SECTORS {
            let row = &g_au[sec * n..(sec + 1) * n];
            let total = row
                .iter()
                .zip(&self.p_ul_macro_mw)
                .map(|(g, p)| g * p)
                .sum();
            r.ul_sector_macro_mw.push(total);
        }
        r.g_au = g_au;
        // Backhaul: [c][s] gains; the donor maximises received power over cells and sectors.
        let bh: Vec<[f64; SECTORS]> = cells
            .iter()
            .map(|c| {
                let msec = Sector {
                    azimuth_deg: c.azimuth_deg,
                    downtilt_deg: s.macro_bs.downtilt_deg,
                };
                let tx = sector_gain_dbi(&s.antenna, msec, c.pos, pos, mech);
                std::array::from_fn(|i| {
                    let rx = sector_gain_dbi(&s.antenna, sectors[i], pos, c.pos, mech);
                    let link = Link {
                        kind: LinkKind::Backhaul,
                        a: c.pos,
                        b: pos,
                        phase,
                        ids: (c.site, k),
                    };
                    gain(s, tx, rx, link)
                })
            })
            .collect();
        let (mut donor, mut dsec) = (0, 0);
        for (c, row) in bh.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                if *v > bh[donor][dsec] {
                    (donor, dsec) = (c, i);
                }
            }
        }
        r.donor = donor as u32;
        r.p_bh_ul_mw = ul_power_mw(s, s.uav.backhaul_max_power_dbm, bh[donor][dsec]);
        r.g_bh = bh.iter().map(|row| row[dsec]).collect();
        r
    }
}
