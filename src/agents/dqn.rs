//! A small hand-written DQN (SPEC.md 10): an online `Mlp` trained with Adam (both in `mlp`)
//! on mini-batches (`minibatch`) from a replay buffer, a target network, and ε-greedy
//! helpers. `DqnConfig::from_settings` reads its hyper-parameters from the scenario's
//! `[agents]` section.
//!
//! The Q-network may have several *branches* of `actions` outputs each (the "action
//! branching" of Tavakoli et al., 2018): branch `b` holds Q_b(s, a_b). A per-UAV agent has one
//! branch; the central CRL agent has one branch per UAV (see `baselines.rs`).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::env::MOVES;
use super::minibatch::Minibatch;
use super::mlp::{Adam, Mlp};
use crate::scenario::agents::AgentSettings;
use crate::simd::Simd;

/// One stored transition (s, a, r, s'). `a` holds one action per branch.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    pub s: Vec<f64>,
    pub a: Vec<usize>,
    /// Reward of arriving at s' [-] (eq. 10 or a local metric, in [0, 1]).
    pub r: f64,
    /// Reward the agent had received on arriving at s [-] (the potential of s for
    /// `DqnConfig::stay_shaping`; ignored without it).
    pub r_s: f64,
    pub s2: Vec<f64>,
}

/// A ring buffer of the last `capacity` transitions, sampled uniformly with replacement.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    capacity: usize,
    items: Vec<Transition>,
    next: usize,
}

impl Replay {
    /// An empty buffer holding at most `capacity` (>= 1) transitions.
    pub fn new(capacity: usize) -> Self {
        Replay {
            capacity: capacity.max(1),
            items: Vec::new(),
            next: 0,
        }
    }

    /// Stores `t`, overwriting the oldest transition when full.
    pub fn push(&mut self, t: Transition) {
        if self.items.len() < self.capacity {
            self.items.push(t);
        } else {
            self.items[self.next] = t;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// Number of stored transitions.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Forgets everything (retrained baseline).
    pub fn clear(&mut self) {
        self.items.clear();
        self.next = 0;
    }

    /// The place of a uniformly drawn transition.
    fn pick(&self, rng: &mut ChaCha8Rng) -> usize {
        rng.random_range(0..self.items.len())
    }
}

/// Hyper-parameters of one DQN (a view of `AgentSettings`, SPEC.md 10).
#[derive(Debug, Clone, PartialEq)]
pub struct DqnConfig {
    /// Layer widths, input first; the last is `branches · actions`.
    pub sizes: Vec<usize>,
    pub branches: usize,
    pub actions: usize,
    pub learning_rate: f64,
    /// Discount γ [-].
    pub gamma: f64,
    pub replay_capacity: usize,
    pub batch_size: usize,
    /// Gradient steps between copies of the online weights into the target network.
    pub target_sync: usize,
    /// Huber loss threshold δ on the TD error (Mnih et al. 2015 clip the error at 1).
    pub huber_delta: f64,
    /// Weight κ of the reward in the TD target y = κ·r + γ·max Q' (`td_target`): 1 is the
    /// textbook target; 1 − γ learns the (1 − γ)-scaled value, a reparametrisation that
    /// leaves the greedy policy unchanged (see `AgentSettings::scaled_values`).
    pub reward_scale: f64,
    /// Variance gain of the output layer's initial weights (`Mlp::new`); 0 starts every
    /// Q-value at exactly 0, so no move is preferred before any experience.
    pub output_gain: f64,
    /// Potential-based shaping with Φ(s) = the value of staying at s forever (`td_target`).
    pub stay_shaping: bool,
    /// Double DQN (`Dqn::next_value`).
    pub double_dqn: bool,
}

impl DqnConfig {
    /// The DQN of `settings` for `inputs` state features and `branches` heads of `MOVES`
    /// (27) moves each.
    pub fn from_settings(settings: &AgentSettings, inputs: usize, branches: usize) -> Self {
        let s = settings;
        let mut sizes = vec![inputs];
        sizes.extend(&s.hidden);
        sizes.push(branches * MOVES);
        DqnConfig {
            sizes,
            branches,
            actions: MOVES,
            learning_rate: s.learning_rate,
            gamma: s.gamma,
            replay_capacity: s.replay_capacity,
            batch_size: s.batch_size,
            target_sync: s.target_sync,
            huber_delta: s.huber_delta,
            reward_scale: if s.scaled_values { 1.0 - s.gamma } else { 1.0 },
            output_gain: s.output_gain,
            stay_shaping: s.stay_shaping,
            double_dqn: s.double_dqn,
        }
    }
}

/// An online network, its target copy, Adam and the replay buffer (Algorithm 1).
#[derive(Debug, Clone)]
pub struct Dqn {
    cfg: DqnConfig,
    pub online: Mlp,
    pub target: Mlp,
    adam: Adam,
    pub replay: Replay,
    updates: usize,
    scratch: Scratch,
}

/// Buffers reused by every gradient step (no allocation in the training loop).
#[derive(Debug, Clone, Default)]
struct Scratch {
    grad: Vec<f64>,
    /// The sampled transitions' places in the replay buffer.
    picks: Vec<usize>,
    /// The online network's pass over the states s (the taken moves' outputs only).
    now: Minibatch,
    /// The target network's pass over s' (bootstrap only).
    next: Minibatch,
    /// The online network's pass over s' (double DQN only).
    chooser: Minibatch,
    /// The outputs of the moves taken, one per branch, sample after sample.
    taken: Vec<usize>,
    /// The loss's derivative at each taken output.
    dout: Vec<f64>,
}

impl Dqn {
    /// Fresh random weights (target = online) from `rng`.
    pub fn new(cfg: DqnConfig, rng: &mut ChaCha8Rng) -> Self {
        let online = Mlp::new(&cfg.sizes, cfg.output_gain, rng);
        let adam = Adam::new(online.params().len(), cfg.learning_rate);
        Dqn {
            target: online.clone(),
            online,
            adam,
            replay: Replay::new(cfg.replay_capacity),
            updates: 0,
            scratch: Scratch::default(),
            cfg,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &DqnConfig {
        &self.cfg
    }

    /// Re-draws the weights and forgets the buffer and the optimiser state.
    pub fn reset(&mut self, rng: &mut ChaCha8Rng) {
        *self = Dqn::new(self.cfg.clone(), rng);
    }

    /// Q-values of state `s`, branch after branch.
    pub fn q_values(&self, s: &[f64]) -> Vec<f64> {
        self.online.forward(s)
    }

    /// The greedy action of each branch; exact ties (e.g. the all-zero initial output layer,
    /// or moves that all lead to the same place) are broken uniformly at random with `rng`,
    /// so that an untrained network has no built-in direction (a first-index rule would
    /// always pick move 0, (-1, -1, -1), and drive every UAV into a grid corner).
    pub fn greedy(&self, s: &[f64], rng: &mut ChaCha8Rng) -> Vec<usize> {
        let q = self.q_values(s);
        q.chunks(self.cfg.actions)
            .map(|b| argmax_random_ties(b, rng))
            .collect()
    }

    /// Stores a transition.
    pub fn remember(&mut self, t: Transition) {
        self.replay.push(t);
    }

    /// Gradient steps taken so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// One gradient step on a uniformly sampled mini-batch against the target
    /// y = κ·r + γ·Q'(s') per branch (`td_target`, `next_value`; no terminal states:
    /// placement never ends). Waits until the buffer holds one batch. Returns the mean
    /// Huber loss.
    pub fn learn(&mut self, rng: &mut ChaCha8Rng) -> Option<f64> {
        if self.replay.len() < self.cfg.batch_size {
            return None;
        }
        // The widest build this CPU runs (`Simd::detect`); no build fuses multiply-adds, so
        // all give the same bits.
        match Simd::detect() {
            // SAFETY: `detect` has checked the CPU for the build's instruction set.
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => unsafe { self.learn_avx512(rng) },
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => unsafe { self.learn_avx2(rng) },
            _ => self.learn_batch(rng),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn learn_avx512(&mut self, rng: &mut ChaCha8Rng) -> Option<f64> {
        self.learn_batch(rng)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn learn_avx2(&mut self, rng: &mut ChaCha8Rng) -> Option<f64> {
        self.learn_batch(rng)
    }

    /// The gradient step of `learn` on a full buffer.
    #[inline(always)]
    fn learn_batch(&mut self, rng: &mut ChaCha8Rng) -> Option<f64> {
        let (na, nb) = (self.cfg.actions, self.cfg.branches);
        let Scratch {
            grad,
            picks,
            now,
            next,
            chooser,
            taken,
            dout,
        } = &mut self.scratch;
        picks.clear();
        picks.extend((0..self.cfg.batch_size).map(|_| self.replay.pick(rng)));
        let batch = || picks.iter().map(|&i| &self.replay.items[i]);
        // With γ = 0 the target is the reward alone: the pass over s' would be multiplied by 0.
        let bootstrap = self.cfg.gamma != 0.0;
        if bootstrap {
            next.forward(&self.target, batch().map(|t| &t.s2[..]), None);
            if self.cfg.double_dqn {
                chooser.forward(&self.online, batch().map(|t| &t.s2[..]), None);
            }
        }
        // The loss reads only the taken moves' values at s.
        taken.clear();
        taken.extend(batch().flat_map(|t| (0..nb).map(move |b| b * na + t.a[b])));
        now.forward(&self.online, batch().map(|t| &t.s[..]), Some(taken));
        let loss = batch_loss(&self.cfg, batch(), [now, next, chooser], dout);
        grad.clear();
        grad.resize(self.online.params().len(), 0.0);
        now.backward(&self.online, taken, dout, grad);
        self.adam.step(self.online.params_mut(), grad);
        self.updates += 1;
        if self.updates.is_multiple_of(self.cfg.target_sync.max(1)) {
            self.target
                .params_mut()
                .copy_from_slice(self.online.params());
        }
        Some(loss)
    }
}

/// The mean Huber loss of a batch against the targets y = κ·r + γ·Q'(s') of each branch, and
/// its derivative at each taken output into `dout` (one per branch, sample after sample),
/// from the passes `[now, next, chooser]`: the online net over s (the taken outputs), and,
/// when γ ≠ 0, the target net over s' and (double DQN) the online net over s'.
fn batch_loss<'a>(
    cfg: &DqnConfig,
    batch: impl Iterator<Item = &'a Transition>,
    [now, next, chooser]: [&Minibatch; 3],
    dout: &mut Vec<f64>,
) -> f64 {
    let (na, nb) = (cfg.actions, cfg.branches);
    let scale = 1.0 / (cfg.batch_size * nb) as f64;
    let mut loss = 0.0;
    dout.clear();
    for (j, t) in batch.enumerate() {
        for b in 0..nb {
            let q_next = if cfg.gamma != 0.0 {
                let branch = b * na..(b + 1) * na;
                let target = &next.outputs(j)[branch.clone()];
                let online = cfg.double_dqn.then(|| &chooser.outputs(j)[branch]);
                next_value(target, online)
            } else {
                0.0
            };
            let (l, g) = huber(
                now.outputs(j)[b] - td_target(t, q_next, cfg),
                cfg.huber_delta,
            );
            loss += l * scale;
            dout.push(g * scale);
        }
    }
    loss
}

/// The bootstrap value Q'(s') of one branch from the target network's values `target`:
/// max_a' Q_target(s', a') (DQN, Algorithm 1), or — given the online network's values
/// `online` — Q_target(s', argmax_a' Q_online(s', a')) (double DQN, van Hasselt et al.
/// 2016), which does not pick and value a move with the same noisy estimate. Ties of the
/// online values go to the first move.
pub fn next_value(target: &[f64], online: Option<&[f64]>) -> f64 {
    match online {
        Some(q) => target[argmax(q)],
        None => target.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// The TD target of Algorithm 1 for transition `t`, given `q_next` = max_a' Q_target(s', a').
///
/// - Reward weight κ (`reward_scale`): y = κ·r + γ·q_next. With κ = 1 it is the textbook
///   target, whose fixed point Q* has values up to max r / (1 − γ). With κ = 1 − γ the fixed
///   point is (1 − γ)·Q*: the same ordering of actions (a positive constant factor), hence
///   the same greedy policy, with values in the rewards' own range.
/// - `stay_shaping` adds the potential-based shaping term F = γ·Φ(s') − Φ(s) of Ng, Harada
///   & Russell (1999) with Φ(x) = κ·r(x)/(1 − γ), the value of staying at x forever in the
///   learner's units (r(s) = `t.r_s`, r(s') = `t.r`). The fixed point becomes
///   Q(s, a) − Φ(s): shifted by a term that does not depend on the action, so again the
///   same greedy policy. What changes is learning: it is equivalent to starting Q at the
///   stay-forever value instead of 0 (Wiewiora 2003), so while the bootstrap is still
///   uninformative the target already ranks moves by the reward change they cause. With
///   κ = 1 − γ the target reduces to y = (r − r_s) + γ·q_next.
pub fn td_target(t: &Transition, q_next: f64, cfg: &DqnConfig) -> f64 {
    let (k, g) = (cfg.reward_scale, cfg.gamma);
    let shaping = if cfg.stay_shaping {
        k / (1.0 - g) * (g * t.r - t.r_s)
    } else {
        0.0
    };
    k * t.r + shaping + g * q_next
}

/// Huber loss and its derivative at error `e`.
fn huber(e: f64, delta: f64) -> (f64, f64) {
    if e.abs() <= delta {
        (0.5 * e * e, e)
    } else {
        (delta * (e.abs() - 0.5 * delta), delta * e.signum())
    }
}

/// Index of the largest value (the first on ties).
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = i;
        }
    }
    best
}

/// Index of the largest value, uniform among exact ties. Draws from `rng` only when there
/// is a tie, so untied choices cost nothing.
pub fn argmax_random_ties(v: &[f64], rng: &mut ChaCha8Rng) -> usize {
    let best = argmax(v);
    let ties = v.iter().filter(|x| **x == v[best]).count();
    if ties < 2 {
        return best;
    }
    let pick = rng.random_range(0..ties);
    v.iter()
        .enumerate()
        .filter(|(_, x)| **x == v[best])
        .nth(pick)
        .map_or(best, |(i, _)| i)
}

/// ε-greedy: with probability `epsilon` a uniform action of `0..n`, else `greedy`.
pub fn epsilon_greedy(greedy: usize, n: usize, epsilon: f64, rng: &mut ChaCha8Rng) -> usize {
    if rng.random::<f64>() < epsilon {
        rng.random_range(0..n)
    } else {
        greedy
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

    #[test]
    fn replay_keeps_the_latest() {
        let mut r = Replay::new(3);
        for i in 0..5 {
            r.push(Transition {
                s: vec![i as f64],
                a: vec![0],
                r: 0.0,
                r_s: 0.0,
                s2: vec![],
            });
        }
        let mut kept: Vec<f64> = r.items.iter().map(|t| t.s[0]).collect();
        kept.sort_by(f64::total_cmp);
        assert_eq!(kept, vec![2.0, 3.0, 4.0]);
    }

    /// `learn` against a step written out with the one-sample passes: γ = 0.9, double DQN,
    /// shaping and three branches, so every part of the target and of the batch's bookkeeping
    /// is used; the new weights and the loss are the same bit for bit.
    #[test]
    fn a_learn_step_is_the_one_sample_step_bit_for_bit() {
        let cfg = DqnConfig {
            sizes: vec![5, 16, 16, 12],
            branches: 3,
            actions: 4,
            learning_rate: 1e-3,
            gamma: 0.9,
            replay_capacity: 100,
            batch_size: 20,
            target_sync: 1000,
            huber_delta: 0.5,
            reward_scale: 0.1,
            output_gain: 1.0,
            stay_shaping: true,
            double_dqn: true,
        };
        let mut rng = stream(5, "test-learn", &[]);
        let mut dqn = Dqn::new(cfg.clone(), &mut rng);
        for p in dqn.target.params_mut() {
            *p += rng.random_range(-0.1..0.1);
        }
        let state = |rng: &mut ChaCha8Rng| (0..5).map(|_| rng.random_range(-1.0..1.0)).collect();
        for _ in 0..50 {
            let (s, s2) = (state(&mut rng), state(&mut rng));
            let a = (0..3).map(|_| rng.random_range(0..4)).collect();
            let (r, r_s) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            dqn.remember(Transition { s, a, r, r_s, s2 });
        }
        let (online, target) = (dqn.online.clone(), dqn.target.clone());
        let mut picks = stream(6, "test-learn", &[]);
        let mut again = picks.clone();
        let loss = dqn.learn(&mut picks).expect("a full batch");

        let (mut grad, mut want_loss) = (vec![0.0; online.params().len()], 0.0);
        let (scale, mut clipped) = (1.0 / 60.0, 0);
        for _ in 0..20 {
            let t = &dqn.replay.items[again.random_range(0..50)];
            let (q_t, q_o) = (target.forward(&t.s2), online.forward(&t.s2));
            let mut acts = Vec::new();
            online.forward_cached(&t.s, &mut acts);
            let mut d = vec![0.0; 12];
            for b in 0..3 {
                let k = b * 4 + t.a[b];
                let q_next = next_value(&q_t[b * 4..b * 4 + 4], Some(&q_o[b * 4..b * 4 + 4]));
                let e = acts[3][k] - td_target(t, q_next, &cfg);
                let (l, g) = huber(e, cfg.huber_delta);
                clipped += usize::from(e.abs() > cfg.huber_delta);
                want_loss += l * scale;
                d[k] = g * scale;
            }
            online.backward(&acts, &d, &mut grad);
        }
        let mut want = online.clone();
        Adam::new(want.params().len(), cfg.learning_rate).step(want.params_mut(), &grad);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(dqn.online.params()), bits(want.params()));
        assert_eq!(loss.to_bits(), want_loss.to_bits());
        // Huber's clip was reached by some errors and not by others.
        assert!(
            clipped > 0 && clipped < 60,
            "{clipped} of 60 errors clipped"
        );
    }

    /// Double DQN's target on a two-action case, by hand. A 1-1-2 network with weights set so
    /// that at s = s' = (1) the hidden unit is 1 and the outputs are the output weights:
    /// online Q(s') = (5, 0), target Q(s') = (1, 2). Transition a = 0, r = 0.5, γ = 0.5,
    /// κ = 1, no shaping, batch 1. DQN: y = 0.5 + 0.5·max(1, 2) = 1.5, error Q(s, 0) − y =
    /// 5 − 1.5 = 3.5, loss 3.5²/2 = 6.125. Double DQN: the online net picks move 0 at s',
    /// valued by the target at 1: y = 1.0, error 4, loss 8.
    #[test]
    fn double_dqn_values_the_online_choice_with_the_target() {
        assert_eq!(next_value(&[1.0, 2.0], None), 2.0);
        assert_eq!(next_value(&[1.0, 2.0], Some(&[5.0, 0.0])), 1.0);
        let loss = |double_dqn: bool| {
            let cfg = DqnConfig {
                sizes: vec![1, 1, 2],
                branches: 1,
                actions: 2,
                learning_rate: 1e-9,
                gamma: 0.5,
                replay_capacity: 1,
                batch_size: 1,
                target_sync: 1000,
                huber_delta: 100.0,
                reward_scale: 1.0,
                output_gain: 0.0,
                stay_shaping: false,
                double_dqn,
            };
            let mut rng = stream(3, "test-double", &[]);
            let mut dqn = Dqn::new(cfg, &mut rng);
            // Layout: w0 (1×1), b0 (1), w1 (2×1), b1 (2).
            dqn.online
                .params_mut()
                .copy_from_slice(&[1.0, 0.0, 5.0, 0.0, 0.0, 0.0]);
            dqn.target
                .params_mut()
                .copy_from_slice(&[1.0, 0.0, 1.0, 2.0, 0.0, 0.0]);
            dqn.remember(Transition {
                s: vec![1.0],
                a: vec![0],
                r: 0.5,
                r_s: 0.0,
                s2: vec![1.0],
            });
            dqn.learn(&mut rng).unwrap()
        };
        assert!((loss(false) - 6.125).abs() < 1e-12, "{}", loss(false));
        assert!((loss(true) - 8.0).abs() < 1e-12, "{}", loss(true));
    }

    /// A 6-state chain: action 1 moves right, action 0 left; reward 1 only on arriving at (or
    /// staying in) the right end. With γ = 0.9 the optimal policy is "right" everywhere, and
    /// Q*(s, right) = 1/(1 - γ) · γ^(steps to the end - 1) is known in closed form.
    #[test]
    fn dqn_learns_a_chain() {
        const N: usize = 6;
        let one_hot =
            |s: usize| -> Vec<f64> { (0..N).map(|i| if i == s { 1.0 } else { 0.0 }).collect() };
        let cfg = DqnConfig {
            sizes: vec![N, 16, 16, 2],
            branches: 1,
            actions: 2,
            learning_rate: 1e-3,
            gamma: 0.9,
            replay_capacity: 2000,
            batch_size: 32,
            target_sync: 50,
            huber_delta: 1.0,
            reward_scale: 1.0,
            output_gain: 1.0,
            stay_shaping: false,
            double_dqn: false,
        };
        let mut rng = stream(7, "test-chain", &[]);
        let mut dqn = Dqn::new(cfg, &mut rng);
        let mut s = 0;
        for step in 0..6000 {
            let eps = (1.0 - step as f64 / 3000.0).max(0.1);
            let g = dqn.greedy(&one_hot(s), &mut rng)[0];
            let a = epsilon_greedy(g, 2, eps, &mut rng);
            let s2 = if a == 1 {
                (s + 1).min(N - 1)
            } else {
                s.saturating_sub(1)
            };
            let r = if s2 == N - 1 { 1.0 } else { 0.0 };
            dqn.remember(Transition {
                s: one_hot(s),
                a: vec![a],
                r,
                r_s: 0.0,
                s2: one_hot(s2),
            });
            dqn.learn(&mut rng);
            s = if step % 40 == 39 { 0 } else { s2 };
        }
        for s in 0..N {
            let q = dqn.q_values(&one_hot(s));
            assert!(q[1] > q[0], "state {s}: Q = {q:?}");
            let steps = (N - 1 - s).max(1) as i32;
            let exact = 0.9f64.powi(steps - 1) / (1.0 - 0.9);
            assert!(
                (q[1] - exact).abs() / exact < 0.15,
                "state {s}: Q(right) = {} vs {exact}",
                q[1]
            );
        }
    }

    fn chain_config(reward_scale: f64, output_gain: f64, stay_shaping: bool) -> DqnConfig {
        DqnConfig {
            sizes: vec![CHAIN, 16, 16, 2],
            branches: 1,
            actions: 2,
            learning_rate: 1e-3,
            gamma: 0.9,
            replay_capacity: 2000,
            batch_size: 32,
            target_sync: 50,
            huber_delta: 1.0,
            reward_scale,
            output_gain,
            stay_shaping,
            double_dqn: false,
        }
    }

    const CHAIN: usize = 6;

    /// Trains `cfg` on the chain of `dqn_learns_a_chain`, feeding `r_s` = the reward received
    /// on arriving at the current state (0 at the left end, where every episode starts).
    fn train_chain(cfg: DqnConfig, seed: u64) -> Dqn {
        let one_hot =
            |s: usize| -> Vec<f64> { (0..CHAIN).map(|i| if i == s { 1.0 } else { 0.0 }).collect() };
        let mut rng = stream(seed, "test-chain", &[]);
        let mut dqn = Dqn::new(cfg, &mut rng);
        let (mut s, mut r_s) = (0, 0.0);
        for step in 0..6000 {
            let eps = (1.0 - step as f64 / 3000.0).max(0.1);
            let g = dqn.greedy(&one_hot(s), &mut rng)[0];
            let a = epsilon_greedy(g, 2, eps, &mut rng);
            let s2 = if a == 1 {
                (s + 1).min(CHAIN - 1)
            } else {
                s.saturating_sub(1)
            };
            let r = if s2 == CHAIN - 1 { 1.0 } else { 0.0 };
            dqn.remember(Transition {
                s: one_hot(s),
                a: vec![a],
                r,
                r_s,
                s2: one_hot(s2),
            });
            dqn.learn(&mut rng);
            (s, r_s) = if step % 40 == 39 { (0, 0.0) } else { (s2, r) };
        }
        dqn
    }

    /// The defaults' reparametrisation on the chain: with κ = 1 − γ and stay shaping the
    /// network must learn u(s, a) = (1 − γ)·Q*(s, a) − r(s) and still prefer "right".
    #[test]
    fn scaled_and_shaped_dqn_learns_the_chain() {
        let g: f64 = 0.9;
        let dqn = train_chain(chain_config(1.0 - g, 0.0, true), 7);
        for s in 0..CHAIN {
            let x: Vec<f64> = (0..CHAIN).map(|i| (i == s) as u8 as f64).collect();
            let q = dqn.q_values(&x);
            assert!(q[1] > q[0], "state {s}: u = {q:?}");
            let steps = (CHAIN - 1 - s).max(1) as i32;
            let q_star = g.powi(steps - 1) / (1.0 - g);
            let r_s = if s == CHAIN - 1 { 1.0 } else { 0.0 };
            let exact = (1.0 - g) * q_star - r_s;
            assert!(
                (q[1] - exact).abs() < 0.1,
                "state {s}: u(right) = {} vs {exact}",
                q[1]
            );
        }
    }

    /// Exact value iteration with `td_target` on a random deterministic MDP: the textbook,
    /// the (1 − γ)-scaled and the scaled + stay-shaped targets have fixed points Q*,
    /// (1 − γ)·Q* and (1 − γ)·Q* − r(s), hence the same greedy policy everywhere.
    #[test]
    fn scaled_and_shaped_targets_keep_the_greedy_policy() {
        let mut rng = stream(3, "test-vi", &[]);
        let (n, na, g) = (12usize, 4usize, 0.99);
        // next[s][a], and the reward of arriving at each state (a function of the state, as
        // in the placement tables).
        let next: Vec<Vec<usize>> = (0..n)
            .map(|_| (0..na).map(|_| rng.random_range(0..n)).collect())
            .collect();
        let reward: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
        let solve = |reward_scale: f64, stay_shaping: bool| -> Vec<Vec<f64>> {
            let mut cfg = chain_config(reward_scale, 0.0, stay_shaping);
            cfg.gamma = g;
            let mut q = vec![vec![0.0; na]; n];
            for _ in 0..20_000 {
                let v: Vec<f64> = q
                    .iter()
                    .map(|row| row.iter().copied().fold(f64::NEG_INFINITY, f64::max))
                    .collect();
                for s in 0..n {
                    for a in 0..na {
                        let s2 = next[s][a];
                        let t = Transition {
                            s: vec![],
                            a: vec![a],
                            r: reward[s2],
                            r_s: reward[s],
                            s2: vec![],
                        };
                        q[s][a] = td_target(&t, v[s2], &cfg);
                    }
                }
            }
            q
        };
        let plain = solve(1.0, false);
        let scaled = solve(1.0 - g, false);
        let shaped = solve(1.0 - g, true);
        let unscaled_shaped = solve(1.0, true);
        for s in 0..n {
            for a in 0..na {
                assert!((scaled[s][a] - (1.0 - g) * plain[s][a]).abs() < 1e-9);
                assert!((shaped[s][a] - (scaled[s][a] - reward[s])).abs() < 1e-9);
                let phi = reward[s] / (1.0 - g);
                assert!((unscaled_shaped[s][a] - (plain[s][a] - phi)).abs() < 1e-6);
            }
            let best = argmax(&plain[s]);
            // No exact ties in a random MDP, so the argmax is the policy.
            assert_eq!(argmax(&scaled[s]), best, "state {s}");
            assert_eq!(argmax(&shaped[s]), best, "state {s}");
            assert_eq!(argmax(&unscaled_shaped[s]), best, "state {s}");
        }
        // The point of scaling: the values live in the rewards' range.
        let top = scaled.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(top <= 1.0 && plain.iter().flatten().any(|x| *x > 10.0));
    }

    #[test]
    fn ties_are_broken_at_random_and_a_zero_output_layer_has_no_direction() {
        let mut rng = stream(5, "test-ties", &[]);
        let v = [0.5, 1.0, 0.2, 1.0, 1.0];
        let mut seen = [0usize; 5];
        for _ in 0..3000 {
            seen[argmax_random_ties(&v, &mut rng)] += 1;
        }
        assert_eq!((seen[0], seen[2]), (0, 0));
        for i in [1, 3, 4] {
            assert!((800..1200).contains(&seen[i]), "{seen:?}");
        }
        assert_eq!(argmax_random_ties(&[0.1, 0.3, 0.2], &mut rng), 1);
        // An untrained network with a zero output layer: every Q is 0 and the greedy move
        // is uniform over the 27, not move 0 = (-1, -1, -1) every time.
        let cfg = DqnConfig {
            sizes: vec![7, 16, 16, 27],
            actions: 27,
            ..chain_config(0.01, 0.0, true)
        };
        let dqn = Dqn::new(cfg, &mut rng);
        let x = [0.3; 7];
        assert!(dqn.q_values(&x).iter().all(|q| *q == 0.0));
        let picks: std::collections::HashSet<usize> =
            (0..200).map(|_| dqn.greedy(&x, &mut rng)[0]).collect();
        assert!(picks.len() > 20, "{picks:?}");
    }
}
