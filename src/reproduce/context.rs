//! What the figures and the claims read: the scenario, its phase tables, the training, and
//! DecRL-AE&VAS's final phase-0 KPIs (the RL case of Fig. 9 and of the claims on it).

use crate::agents::{Method, Training};
use crate::error::{Error, Result};
use crate::kpi::Kpis;
use crate::scenario::Scenario;
use crate::table::PhaseTable;

/// The inputs of every figure and claim.
#[derive(Debug, Clone)]
pub struct Context<'a> {
    pub scenario: &'a Scenario,
    /// Phase p at position p.
    pub tables: &'a [PhaseTable],
    pub training: &'a Training,
    /// MC-user KPIs of DecRL-AE&VAS's placement after the last iteration of phase 0, per
    /// seed.
    pub rl: Vec<Kpis>,
}

impl<'a> Context<'a> {
    /// The context of a run; DecRL-AE&VAS must be among the trained methods.
    pub fn new(
        scenario: &'a Scenario,
        tables: &'a [PhaseTable],
        training: &'a Training,
    ) -> Result<Self> {
        let rl = rl_kpis(&tables[0], training)?;
        Ok(Context {
            scenario,
            tables,
            training,
            rl,
        })
    }

    /// The phase-0 table: the training phase, which the map, Fig. 5 and Fig. 9 show.
    pub fn t0(&self) -> &'a PhaseTable {
        &self.tables[0]
    }
}

/// The MC-user KPIs of DecRL-AE&VAS's final phase-0 placement of each seed.
fn rl_kpis(t0: &PhaseTable, training: &Training) -> Result<Vec<Kpis>> {
    let runs = training
        .runs(Method::DecrlAeVas)
        .ok_or_else(|| Error::Invalid("no DecRL-AE&VAS run".into()))?;
    runs.seeds
        .iter()
        .map(|s| {
            let last = s.last(0).ok_or_else(|| {
                Error::Invalid(format!("seed {} has no phase-0 iteration", s.seed))
            })?;
            let idx = last.record.obs.index;
            t0.rows.get(idx).map(|r| r.kpi.mc).ok_or_else(|| {
                Error::Invalid(format!("placement {idx} is not in the phase-0 table"))
            })
        })
        .collect()
}

/// A method's name as the paper writes it (the figures' labels).
pub fn paper_name(m: Method) -> &'static str {
    match m {
        Method::DecrlAeVas => "DecRL-AE&VAS",
        Method::Crl => "baseline CRL",
        Method::Irl => "baseline IRL",
        Method::DecrlRetrained => "retrained DecRL",
        Method::HillClimb => "hill climbing (not in paper)",
        Method::Annealing => "simulated annealing (not in paper)",
    }
}
