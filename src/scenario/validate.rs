//! Validation of a scenario: every field checked against its range, errors naming the field
//! (`Error::Field`).

use super::schema::{Profile, Scenario};
use super::MAX_UAV_HEIGHT_M;
use crate::error::{Error, Result};

impl Scenario {
    /// Checks every field; the error names the field and the problem.
    pub fn validate(&self) -> Result<()> {
        let l = &self.layout;
        positive("layout.isd_m", l.isd_m)?;
        positive("layout.carrier_ghz", l.carrier_ghz)?;
        positive("layout.bandwidth_hz", l.bandwidth_hz)?;
        finite("layout.noise_psd_dbm_hz", l.noise_psd_dbm_hz)?;
        non_negative("layout.noise_figure_db", l.noise_figure_db)?;
        for (i, a) in l.sector_azimuths_deg.iter().enumerate() {
            finite(&format!("layout.sector_azimuths_deg[{i}]"), *a)?;
        }
        positive("macro_bs.height_m", self.macro_bs.height_m)?;
        finite("macro_bs.power_dbm", self.macro_bs.power_dbm)?;
        in_range(
            "macro_bs.downtilt_deg",
            self.macro_bs.downtilt_deg,
            -90.0,
            90.0,
        )?;
        finite("uav.power_dbm", self.uav.power_dbm)?;
        in_range("uav.downtilt_deg", self.uav.downtilt_deg, -90.0, 90.0)?;
        finite(
            "uav.backhaul_max_power_dbm",
            self.uav.backhaul_max_power_dbm,
        )?;
        finite(
            "uav.range_expansion_bias_db",
            self.uav.range_expansion_bias_db,
        )?;
        finite("antenna.max_gain_dbi", self.antenna.max_gain_dbi)?;
        positive("antenna.beamwidth_deg", self.antenna.beamwidth_deg)?;
        non_negative(
            "antenna.max_attenuation_db",
            self.antenna.max_attenuation_db,
        )?;
        self.validate_users()?;
        self.validate_candidates()?;
        self.validate_propagation()?;
        self.validate_link()?;
        self.agents.validate()?;
        Ok(())
    }

    fn validate_users(&self) -> Result<()> {
        let u = &self.users;
        if u.count == 0 {
            return Err(field("users.count", "must be at least 1"));
        }
        positive("users.height_m", u.height_m)?;
        finite("users.max_power_dbm", u.max_power_dbm)?;
        non_negative("users.min_site_distance_m", u.min_site_distance_m)?;
        if u.min_site_distance_m >= self.layout.isd_m / 2.0 {
            return Err(field(
                "users.min_site_distance_m",
                "must be below half the ISD",
            ));
        }
        positive("mc_area.radius_m", self.mc_area.radius_m)?;
        if self.team_users() > u.count {
            return Err(field(
                "teams.count",
                &format!(
                    "teams.count × teams.size = {} exceeds users.count = {}",
                    self.team_users(),
                    u.count
                ),
            ));
        }
        non_negative("teams.speed_kmh", self.teams.speed_kmh)?;
        non_negative("teams.member_radius_m", self.teams.member_radius_m)?;
        if self.teams.count > 0 && self.teams.member_radius_m >= self.mc_area.radius_m {
            return Err(field(
                "teams.member_radius_m",
                "must be below mc_area.radius_m",
            ));
        }
        if self.phases.count == 0 {
            return Err(field("phases.count", "must be at least 1"));
        }
        non_negative("phases.interval_s", self.phases.interval_s)?;
        Ok(())
    }

    fn validate_candidates(&self) -> Result<()> {
        let c = &self.candidates;
        for m in 0..3 {
            let g = c.grid(m);
            axis(&format!("candidates.uav{}.x_m", m + 1), &g.x_m)?;
            axis(&format!("candidates.uav{}.y_m", m + 1), &g.y_m)?;
        }
        axis("candidates.z_m", &c.z_m)?;
        for z in &c.z_m {
            if *z <= self.users.height_m {
                return Err(field(
                    "candidates.z_m",
                    "every height must exceed users.height_m",
                ));
            }
            if *z > MAX_UAV_HEIGHT_M {
                return Err(field(
                    "candidates.z_m",
                    &format!(
                        "height {z} m is above {MAX_UAV_HEIGHT_M} m, outside the UMa model \
                         (TR 36.777 UMa-AV is not implemented)"
                    ),
                ));
            }
        }
        non_negative("candidates.min_site_separation_m", c.min_site_separation_m)?;
        for m in 0..3 {
            if crate::layout::ground_points(self, m).is_empty() {
                return Err(field(
                    "candidates.min_site_separation_m",
                    &format!("the separation rule leaves UAV{} no candidate", m + 1),
                ));
            }
        }
        Ok(())
    }

    fn validate_propagation(&self) -> Result<()> {
        let p = &self.propagation;
        non_negative("propagation.sigma_los_db", p.sigma_los_db)?;
        non_negative("propagation.sigma_nlos_db", p.sigma_nlos_db)?;
        if p.shadow_fading && p.profile != Profile::Tr38901 {
            return Err(field(
                "propagation.shadow_fading",
                "shadow fading is part of profile \"38901\" only",
            ));
        }
        if self.antenna.mechanical_tilt && p.profile != Profile::Tr38901 {
            return Err(field(
                "antenna.mechanical_tilt",
                "mechanical tilt is an option of profile \"38901\" only",
            ));
        }
        Ok(())
    }

    fn validate_link(&self) -> Result<()> {
        let t = &self.tdd;
        for (name, v) in [
            ("tdd.dl1", t.dl1),
            ("tdd.dl2", t.dl2),
            ("tdd.ul1", t.ul1),
            ("tdd.ul2", t.ul2),
        ] {
            in_range(name, v, 0.0, 1.0)?;
        }
        let sum = t.dl1 + t.dl2 + t.ul1 + t.ul2;
        if (sum - 1.0).abs() > 1e-9 {
            return Err(field(
                "tdd",
                &format!("the four time fractions sum to {sum:.6}, not 1"),
            ));
        }
        finite("power_control.p0_dbm", self.power_control.p0_dbm)?;
        in_range("power_control.alpha", self.power_control.alpha, 0.0, 1.0)?;
        finite("link.drop_threshold_db", self.link.drop_threshold_db)?;
        for i in 0..2 {
            positive(
                &format!("link.truncated_attenuation[{i}]"),
                self.link.truncated_attenuation[i],
            )?;
            finite(
                &format!("link.truncated_sinr_min_db[{i}]"),
                self.link.truncated_sinr_min_db[i],
            )?;
            positive(
                &format!("link.truncated_max_bps_hz[{i}]"),
                self.link.truncated_max_bps_hz[i],
            )?;
        }
        let w = &self.reward;
        for (name, v) in [
            ("reward.drop", w.drop),
            ("reward.p5", w.p5),
            ("reward.p50", w.p50),
        ] {
            in_range(name, v, 0.0, 1.0)?;
        }
        let sum = w.drop + w.p5 + w.p50;
        if (sum - 1.0).abs() > 1e-9 {
            return Err(field(
                "reward",
                &format!("the weights sum to {sum:.6}, not 1"),
            ));
        }
        Ok(())
    }
}

fn field(name: &str, problem: &str) -> Error {
    Error::Field {
        field: name.to_string(),
        problem: problem.to_string(),
    }
}

fn finite(name: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(field(name, &format!("must be a finite number, got {v}")))
    }
}

fn positive(name: &str, v: f64) -> Result<()> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(field(name, &format!("must be > 0, got {v}")))
    }
}

fn non_negative(name: &str, v: f64) -> Result<()> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(field(name, &format!("must be >= 0, got {v}")))
    }
}

fn in_range(name: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    finite(name, v)?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(field(name, &format!("must be in [{lo}, {hi}], got {v}")))
    }
}

fn axis(name: &str, values: &[f64]) -> Result<()> {
    if values.is_empty() {
        return Err(field(name, "must list at least one value"));
    }
    for v in values {
        finite(name, *v)?;
    }
    if values.windows(2).any(|w| w[1] <= w[0]) {
        return Err(field(name, "values must be strictly ascending"));
    }
    Ok(())
}
