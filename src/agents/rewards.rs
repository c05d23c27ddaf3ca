//! What the agents learn from and what the searches optimise (SPEC.md 10, `[agents] reward`):
//! eq. 10 (the paper's), eq. 9's global R, or the difference reward. Every method of one
//! training observes the same objective, so a comparison is about the method.

use super::env::{Env, Observation, STAY};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::reward::agent_reward;
use crate::scenario::agents::RewardSource;

/// The reward every UAV of a fully connected team gets under eq. 10 (all others as
/// neighbours): the mean of M1..M3.
pub fn team_reward(local: &[f64; UAVS]) -> f64 {
    let others: Vec<usize> = (1..UAVS).collect();
    agent_reward(local, 0, &others)
}

/// The team objective of a placement under `source`: the mean of M1..M3 for eq. 10, R for
/// the global and the difference reward (the difference reward is a per-UAV share of R).
/// The searches and CRL optimise it, and the best placement held is chosen by it.
pub fn objective(source: RewardSource, obs: &Observation) -> f64 {
    match source {
        RewardSource::Eq10 => team_reward(&obs.m),
        RewardSource::Global | RewardSource::Difference => obs.reward,
    }
}

/// Table lookups one step of the learners costs: the placement reached, and for the
/// difference reward one counterfactual per UAV (the placement with that UAV held). The
/// searches get this many lookups per learner step.
pub fn lookups_per_step(source: RewardSource) -> usize {
    match source {
        RewardSource::Difference => 1 + UAVS,
        RewardSource::Eq10 | RewardSource::Global => 1,
    }
}

/// What each agent receives after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRewards {
    /// The reward the agent learns from (its transitions' r).
    pub learn: [f64; UAVS],
    /// The reward level AE and VAS compare from step to step: eq. 10's value (IRL: M_m)
    /// under eq. 10, else R. The difference reward measures a move, not a placement, so a
    /// "drop" of it would say nothing about the placement.
    pub level: [f64; UAVS],
}

/// The rewards of the step that took the UAVs from candidates `before` by `moves` to the
/// row `obs` of the environment's current phase. With `exchange` (DecRL, CRL) eq. 10
/// averages every UAV's metric; without it (IRL) eq. 10 is the agent's own M_m.
pub fn step_rewards(
    env: &Env,
    source: RewardSource,
    exchange: bool,
    before: [usize; UAVS],
    moves: [usize; UAVS],
    obs: &Observation,
) -> StepRewards {
    step_rewards_in(env, env.phase(), source, exchange, before, moves, obs)
}

/// `step_rewards` of a step looked up in phase `phase`, whatever the environment's own
/// phase: what a batch of episodes over one environment (`Episodes`, the Python
/// environments) needs, each episode in a phase of its own.
pub fn step_rewards_in(
    env: &Env,
    phase: usize,
    source: RewardSource,
    exchange: bool,
    before: [usize; UAVS],
    moves: [usize; UAVS],
    obs: &Observation,
) -> StepRewards {
    let eq10 = |m: usize| {
        if exchange {
            let neighbours: Vec<usize> = (0..UAVS).filter(|c| *c != m).collect();
            agent_reward(&obs.m, m, &neighbours)
        } else {
            obs.m[m]
        }
    };
    match source {
        RewardSource::Eq10 => {
            let r = std::array::from_fn(eq10);
            StepRewards { learn: r, level: r }
        }
        RewardSource::Global => StepRewards {
            learn: [obs.reward; UAVS],
            level: [obs.reward; UAVS],
        },
        RewardSource::Difference => StepRewards {
            learn: std::array::from_fn(|m| obs.reward - held_still(env, phase, before, moves, m)),
            level: [obs.reward; UAVS],
        },
    }
}

/// R in phase `phase` of the placement the step would have reached had UAV `m` stayed (its
/// counterfactual).
fn held_still(
    env: &Env,
    phase: usize,
    before: [usize; UAVS],
    moves: [usize; UAVS],
    m: usize,
) -> f64 {
    let mut held = moves;
    held[m] = STAY;
    env.observe_at(phase, env.successor(before, held)).reward
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::env::tests::synthetic_table;
    use crate::scenario::Scenario;

    /// On a table with R(c) = (c0 + 2·c1·c2) / 1000 (candidate indices c), the difference
    /// reward of UAV m is R(after) minus R with c_m back at its start: UAV 0 stays, so its
    /// share is 0; UAV 1's is 2·(a1 − c1)·a2 / 1000 and UAV 2's 2·a1·(a2 − c2) / 1000,
    /// with a = the candidates after the step.
    #[test]
    fn difference_reward_is_r_minus_r_with_the_uav_held() {
        let s = Scenario::paper();
        let r = |c: [usize; UAVS]| (c[0] as f64 + 2.0 * (c[1] * c[2]) as f64) / 1000.0;
        let tables = [synthetic_table(&s, 0, |c| (r(c), [0.0; UAVS]))];
        let mut env = Env::new(&s, &tables).unwrap();
        let start = [5, 9, 11];
        env.place(start);
        // UAV 0 stays, UAV 1 moves +x, UAV 2 moves +y.
        let moves = [STAY, 22, 16];
        let obs = env.step(moves);
        let a = env.candidates();
        assert!(
            a[0] == start[0] && a[1] != start[1] && a[2] != start[2],
            "{a:?}"
        );
        let got = step_rewards(&env, RewardSource::Difference, true, start, moves, &obs);
        let want = [
            0.0,
            2.0 * (a[1] as f64 - 9.0) * a[2] as f64 / 1000.0,
            2.0 * a[1] as f64 * (a[2] as f64 - 11.0) / 1000.0,
        ];
        for m in 0..UAVS {
            assert!(
                (got.learn[m] - want[m]).abs() < 1e-12,
                "{m}: {got:?} vs {want:?}"
            );
            assert_eq!(got.level[m], r(a));
        }
        let global = step_rewards(&env, RewardSource::Global, true, start, moves, &obs);
        assert_eq!(global.learn, [r(a); UAVS]);
        // In another phase than the environment's own, both placements are looked up there:
        // phase 1's R is 3·R of phase 0.
        let tables = [
            synthetic_table(&s, 0, |c| (r(c), [0.0; UAVS])),
            synthetic_table(&s, 1, |c| (3.0 * r(c), [0.0; UAVS])),
        ];
        let env = Env::new(&s, &tables).unwrap();
        let obs1 = env.observe_at(1, a);
        let got1 = step_rewards_in(&env, 1, RewardSource::Difference, true, start, moves, &obs1);
        for m in 0..UAVS {
            assert!(
                (got1.learn[m] - 3.0 * want[m]).abs() < 1e-12,
                "{m}: {got1:?} vs 3 × {want:?}"
            );
        }
        assert_eq!(lookups_per_step(RewardSource::Difference), 4);
    }
}
