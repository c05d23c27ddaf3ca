//! A batch of independent episodes over one `Env`: what the Python environments
//! (`skyhaul.envs`) step, one episode for the single environments and N for the vector one,
//! all N in one call.
//!
//! An episode runs through a schedule of (phase, steps) entries in order, as `train` runs
//! through its phases: every step applies the three UAVs' moves (`Env::successor`, the move
//! rule of SPEC.md 10) and looks up the new placement in the entry's phase; a phase switch
//! keeps the positions. The episode is truncated after the schedule's last step (there is no
//! terminal state). The batch shares the environment's move graph and tables; each episode
//! holds only its candidates, its step count and its random stream (for random starts).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::env::{Env, Observation, MOVES, STAY};
use super::rewards::{step_rewards_in, StepRewards};
use crate::error::{Error, Result};
// The learners, figures and reports are for the paper's three UAVs (tables of other counts are refused).
use crate::layout::PAPER_UAVS as UAVS;
use crate::scenario::agents::RewardSource;

/// Where an episode starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// Uniformly random candidates per UAV, from the episode's random stream.
    Random,
    /// These per-UAV candidates.
    Fixed([usize; UAVS]),
}

/// What one reset or step of an episode gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The row of the placement reached, in `phase`.
    pub obs: Observation,
    /// Per-UAV candidates after the step.
    pub cand: [usize; UAVS],
    /// Per-UAV candidates before the step (a reset's: its start).
    pub before: [usize; UAVS],
    /// The moves of the step (a reset's: every UAV stays).
    pub moves: [usize; UAVS],
    /// The phase whose table gave `obs`.
    pub phase: usize,
    /// Steps taken in this episode so far.
    pub t: usize,
    /// The schedule's last step was this one: the episode is over.
    pub truncated: bool,
    /// This is a reset (`step_all` resets an episode that was over instead of stepping it).
    pub reset: bool,
}

#[derive(Debug, Clone)]
struct Slot {
    cand: [usize; UAVS],
    t: usize,
    /// Schedule entry of the next step.
    entry: usize,
    /// The phase of the last lookup (the reset's or the last step's).
    phase: usize,
    rng: ChaCha8Rng,
}

/// N episodes over one environment.
#[derive(Debug, Clone)]
pub struct Episodes<'t> {
    env: Env<'t>,
    schedule: Vec<(usize, usize)>,
    /// Cumulative step count at the end of each schedule entry.
    ends: Vec<usize>,
    start: Start,
    slots: Vec<Slot>,
}

impl<'t> Episodes<'t> {
    /// `n` episodes over `env` with `schedule` ((phase, steps) entries, each phase in the
    /// environment's tables, each with at least one step) from `start`, each episode's random
    /// stream seeded from `seed` and its number. Every episode is reset.
    pub fn new(
        env: Env<'t>,
        schedule: Vec<(usize, usize)>,
        start: Start,
        n: usize,
        seed: u64,
    ) -> Result<Self> {
        if n == 0 {
            return Err(Error::Invalid("num_envs must be at least 1".into()));
        }
        if schedule.is_empty() {
            return Err(Error::Invalid(
                "the phase schedule is empty; give at least one (phase, steps) entry".into(),
            ));
        }
        let mut ends = Vec::with_capacity(schedule.len());
        let mut total = 0usize;
        for (i, &(phase, steps)) in schedule.iter().enumerate() {
            if phase >= env.phases() {
                return Err(Error::Invalid(format!(
                    "schedule entry {i}: phase {phase} has no table; the tables hold phases 0..={}",
                    env.phases() - 1
                )));
            }
            if steps == 0 {
                return Err(Error::Invalid(format!(
                    "schedule entry {i}: steps 0 is out of range; valid: integer ≥ 1"
                )));
            }
            total = total.checked_add(steps).ok_or_else(|| {
                Error::Invalid("the schedule's steps add up past the integer range".into())
            })?;
            ends.push(total);
        }
        if let Start::Fixed(c) = start {
            let counts = env.counts();
            for m in 0..UAVS {
                if c[m] >= counts[m] {
                    return Err(Error::Invalid(format!(
                        "start: UAV{} candidate {} is out of range; valid: 0..={}",
                        m + 1,
                        c[m],
                        counts[m] - 1
                    )));
                }
            }
        }
        let slots = (0..n)
            .map(|i| Slot {
                cand: [0; UAVS],
                t: 0,
                entry: 0,
                phase: 0,
                rng: episode_rng(seed.wrapping_add(i as u64)),
            })
            .collect();
        let mut e = Episodes {
            env,
            schedule,
            ends,
            start,
            slots,
        };
        for i in 0..n {
            e.reset(i, None);
        }
        Ok(e)
    }

    /// Number of episodes.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Never true: `new` refuses an empty batch.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The environment (move graph, placements, tables).
    pub fn env(&self) -> &Env<'t> {
        &self.env
    }

    /// The schedule's total number of steps: an episode's length.
    pub fn episode_steps(&self) -> usize {
        *self.ends.last().unwrap_or(&0)
    }

    /// Episode `i`'s per-UAV candidates.
    pub fn candidates(&self, i: usize) -> [usize; UAVS] {
        self.slots[i].cand
    }

    /// The phase episode `i`'s candidates were last looked up in.
    pub fn phase(&self, i: usize) -> usize {
        self.slots[i].phase
    }

    /// What each agent receives for step `s` of one of these episodes under `source`
    /// (`exchange` as in `step_rewards`): the learners' rewards, looked up in the step's phase.
    pub fn rewards(&self, s: &Step, source: RewardSource, exchange: bool) -> StepRewards {
        step_rewards_in(
            &self.env, s.phase, source, exchange, s.before, s.moves, &s.obs,
        )
    }

    /// Restarts episode `i` at step 0 of the schedule, from the start (with `seed`, first
    /// reseeding the episode's random stream, so the same seed gives the same start).
    pub fn reset(&mut self, i: usize, seed: Option<u64>) -> Step {
        let slot = &mut self.slots[i];
        if let Some(s) = seed {
            slot.rng = episode_rng(s);
        }
        slot.cand = match self.start {
            Start::Random => self.env.random_candidates(&mut slot.rng),
            Start::Fixed(c) => c,
        };
        slot.t = 0;
        slot.entry = 0;
        let phase = self.schedule[0].0;
        slot.phase = phase;
        Step {
            obs: self.env.observe_at(phase, slot.cand),
            cand: slot.cand,
            before: slot.cand,
            moves: [STAY; UAVS],
            phase,
            t: 0,
            truncated: false,
            reset: true,
        }
    }

    /// One step of episode `i` with per-UAV moves `moves` (each < 27). Refuses a move out of
    /// range and an episode that is over (reset it first).
    pub fn step(&mut self, i: usize, moves: [usize; UAVS]) -> Result<Step> {
        if let Some(m) = moves.iter().position(|a| *a >= MOVES) {
            return Err(Error::Invalid(format!(
                "UAV{} action {} is out of range; valid: 0..={}",
                m + 1,
                moves[m],
                MOVES - 1
            )));
        }
        if self.slots[i].entry >= self.schedule.len() {
            return Err(Error::Invalid(
                "the episode is over (truncated); call reset() before stepping again".into(),
            ));
        }
        Ok(self.advance(i, moves))
    }

    /// Steps every episode at once, `moves[i]` for episode i, into `out[i]`; an episode that
    /// was over is reset instead (its moves ignored, `reset` set), Gymnasium's next-step
    /// autoreset. Refuses a move out of range, or lengths other than `len()`, before
    /// changing anything.
    pub fn step_all(&mut self, moves: &[[usize; UAVS]], out: &mut [Step]) -> Result<()> {
        if moves.len() != self.slots.len() || out.len() != self.slots.len() {
            return Err(Error::Invalid(format!(
                "{} actions for {} environments",
                moves.len(),
                self.slots.len()
            )));
        }
        if let Some((i, m)) = moves
            .iter()
            .enumerate()
            .find_map(|(i, mv)| mv.iter().position(|a| *a >= MOVES).map(|m| (i, m)))
        {
            return Err(Error::Invalid(format!(
                "environment {i}: UAV{} action {} is out of range; valid: 0..={}",
                m + 1,
                moves[i][m],
                MOVES - 1
            )));
        }
        for (i, (mv, o)) in moves.iter().zip(out.iter_mut()).enumerate() {
            *o = if self.slots[i].entry >= self.schedule.len() {
                self.reset(i, None)
            } else {
                self.advance(i, *mv)
            };
        }
        Ok(())
    }

    /// The step itself; the moves are checked and the episode is not over.
    fn advance(&mut self, i: usize, moves: [usize; UAVS]) -> Step {
        let slot = &mut self.slots[i];
        let phase = self.schedule[slot.entry].0;
        let before = slot.cand;
        slot.cand = self.env.successor(before, moves);
        slot.phase = phase;
        slot.t += 1;
        if slot.t == self.ends[slot.entry] {
            slot.entry += 1;
        }
        Step {
            obs: self.env.observe_at(phase, slot.cand),
            cand: slot.cand,
            before,
            moves,
            phase,
            t: slot.t,
            truncated: slot.entry == self.schedule.len(),
            reset: false,
        }
    }
}

fn episode_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::env::tests::synthetic_table;
    use crate::agents::rewards::step_rewards;
    use crate::placement::Placements;
    use crate::scenario::Scenario;
    use crate::table::PhaseTable;

    fn tables(s: &Scenario, phases: usize) -> Vec<PhaseTable> {
        let p = Placements::new(s);
        (0..phases)
            .map(|ph| {
                synthetic_table(s, ph, |c| {
                    (p.index(c) as f64 + 1e6 * ph as f64, c.map(|x| x as f64))
                })
            })
            .collect()
    }

    #[test]
    fn an_episode_is_the_training_loop_of_its_schedule() {
        // The reference is `Env` driven as `train::run` drives it: set the phase, step.
        let s = Scenario::paper();
        let t = tables(&s, 3);
        let env = Env::new(&s, &t).unwrap();
        let schedule = vec![(0, 4), (2, 3), (1, 2)];
        let start = [3, 5, 7];
        let mut e =
            Episodes::new(env.clone(), schedule.clone(), Start::Fixed(start), 1, 0).unwrap();
        assert_eq!(e.episode_steps(), 9);
        let mut reference = env;
        reference.place(start);
        let mut k = 0;
        for (phase, steps) in schedule {
            reference.set_phase(phase).unwrap();
            for _ in 0..steps {
                let moves = [k % MOVES, (5 * k + 3) % MOVES, (11 * k + 7) % MOVES];
                let before = reference.candidates();
                let want = reference.step(moves);
                let got = e.step(0, moves).unwrap();
                k += 1;
                assert_eq!(got.obs, want);
                for source in [
                    RewardSource::Eq10,
                    RewardSource::Global,
                    RewardSource::Difference,
                ] {
                    for ex in [true, false] {
                        let learner = step_rewards(&reference, source, ex, before, moves, &want);
                        assert_eq!(e.rewards(&got, source, ex), learner, "{source:?} {ex}");
                    }
                }
                assert_eq!(got.phase, phase);
                assert_eq!(e.phase(0), phase);
                assert_eq!(got.cand, reference.candidates());
                assert_eq!(got.t, k);
                assert_eq!(got.truncated, k == 9);
            }
        }
        let e2 = e.step(0, [STAY_; UAVS]).unwrap_err().to_string();
        assert!(e2.contains("reset"), "{e2}");
        assert!(e.reset(0, None).cand == start);
    }

    const STAY_: usize = crate::agents::env::STAY;

    #[test]
    fn step_all_equals_stepping_each_and_resets_finished_episodes_next_step() {
        let s = Scenario::paper();
        let t = tables(&s, 1);
        let env = Env::new(&s, &t).unwrap();
        let n = 5;
        let mut batch = Episodes::new(env.clone(), vec![(0, 2)], Start::Random, n, 42).unwrap();
        let mut single: Vec<Episodes> = (0..n)
            .map(|i| {
                let mut e = Episodes::new(env.clone(), vec![(0, 2)], Start::Random, 1, 0).unwrap();
                // Episode i of the batch has stream seed 42 + i.
                e.reset(0, Some(42 + i as u64));
                e
            })
            .collect();
        for (i, e) in single.iter().enumerate() {
            assert_eq!(batch.candidates(i), e.candidates(0));
        }
        let blank = batch.reset(0, Some(42));
        let mut out = vec![blank; n];
        for round in 0..3 {
            let moves: Vec<[usize; UAVS]> = (0..n)
                .map(|i| {
                    [
                        (i + round) % MOVES,
                        (2 * i + 1) % MOVES,
                        (round * 7) % MOVES,
                    ]
                })
                .collect();
            batch.step_all(&moves, &mut out).unwrap();
            for i in 0..n {
                if round < 2 {
                    assert_eq!(out[i], single[i].step(0, moves[i]).unwrap());
                } else {
                    // After the 2-step episode ended, the next call resets.
                    assert!(out[i].reset && out[i].t == 0);
                }
            }
            assert_eq!(out.iter().all(|o| o.truncated), round == 1);
        }
        let bad = vec![[0, 27, 0]; n];
        let e = batch.step_all(&bad, &mut out).unwrap_err().to_string();
        assert!(e.contains("action 27 is out of range"), "{e}");
    }

    #[test]
    fn bad_schedules_and_starts_are_refused_by_name() {
        let s = Scenario::paper();
        let t = tables(&s, 2);
        let env = Env::new(&s, &t).unwrap();
        let err = |sch: Vec<(usize, usize)>, st: Start, n: usize| {
            Episodes::new(env.clone(), sch, st, n, 0)
                .unwrap_err()
                .to_string()
        };
        assert!(err(vec![(2, 1)], Start::Random, 1).contains("phase 2 has no table"));
        assert!(err(vec![(0, 0)], Start::Random, 1).contains("steps 0"));
        assert!(err(vec![], Start::Random, 1).contains("empty"));
        assert!(err(vec![(0, 1)], Start::Random, 0).contains("num_envs"));
        assert!(err(vec![(0, 1)], Start::Fixed([0, 99, 0]), 1).contains("UAV2 candidate 99"));
    }
}
