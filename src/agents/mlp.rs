//! The networks under every learner (SPEC.md 10): a ReLU MLP with a linear output, its
//! one-sample forward and backward passes, and Adam. Everything is f64 and allocation-light;
//! the networks are tiny (7-16-16-27), so clarity beats SIMD here. `minibatch` runs the same
//! passes over a batch, bit for bit; `dqn` trains an `Mlp` with them.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A fully connected network: ReLU on hidden layers, linear output. Parameters live in one
/// flat vector (layer by layer: weights row-major `out × in`, then biases), which makes Adam
/// and the weight averaging of Algorithm 3 plain element-wise loops.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    params: Vec<f64>,
    /// Start of each layer's block in `params` (kept so that passes need no allocation).
    offsets: Vec<usize>,
}

impl Mlp {
    /// A network of layer widths `sizes` (input first, output last), He-initialised from
    /// `rng`: uniform weights of variance 2/fan_in keep ReLU activations at unit scale; the
    /// output layer's weights are drawn with variance `output_gain`/fan_in (0 gives an all-zero
    /// output layer: every output starts equal, see `DqnConfig::output_gain`); biases start
    /// at 0.
    pub fn new(sizes: &[usize], output_gain: f64, rng: &mut ChaCha8Rng) -> Self {
        let mut offsets = Vec::with_capacity(sizes.len());
        let mut n = 0;
        for l in 0..sizes.len() - 1 {
            offsets.push(n);
            n += (sizes[l] + 1) * sizes[l + 1];
        }
        let mut params = Vec::with_capacity(n);
        for l in 0..sizes.len() - 1 {
            let (fan_in, fan_out) = (sizes[l], sizes[l + 1]);
            let gain = if l + 2 == sizes.len() {
                output_gain
            } else {
                2.0
            };
            let bound = (3.0 * gain / fan_in as f64).sqrt();
            if bound > 0.0 {
                params.extend((0..fan_in * fan_out).map(|_| rng.random_range(-bound..bound)));
            } else {
                params.extend(std::iter::repeat_n(0.0, fan_in * fan_out));
            }
            params.extend(std::iter::repeat_n(0.0, fan_out));
        }
        Mlp {
            sizes: sizes.to_vec(),
            params,
            offsets,
        }
    }

    /// Input width.
    pub fn inputs(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn outputs(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// Number of weight layers.
    pub fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Width of layer boundary `l` (0: the input, `layers()`: the output).
    pub fn width(&self, l: usize) -> usize {
        self.sizes[l]
    }

    /// Start of layer `l`'s block in `params`.
    pub fn offset(&self, l: usize) -> usize {
        self.offsets[l]
    }

    /// Layer `l`: its weights (row-major `n_out × n_in`), biases, `n_in` and `n_out`.
    pub fn layer(&self, l: usize) -> (&[f64], &[f64], usize, usize) {
        let (off, n_in, n_out) = (self.offsets[l], self.sizes[l], self.sizes[l + 1]);
        let (w, rest) = self.params[off..].split_at(n_in * n_out);
        (w, &rest[..n_out], n_in, n_out)
    }

    /// All parameters, flat.
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// All parameters, flat and writable (weight averaging, tests).
    pub fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// The network's output for one input.
    pub fn forward(&self, x: &[f64]) -> Vec<f64> {
        let mut acts = Vec::new();
        self.forward_cached(x, &mut acts);
        acts.pop().unwrap_or_default()
    }

    /// Forward pass keeping every layer's output: `acts[0]` is the input, `acts[l + 1]` the
    /// output of layer `l` (after ReLU except for the last).
    pub fn forward_cached(&self, x: &[f64], acts: &mut Vec<Vec<f64>>) {
        self.forward_outputs(x, acts, None);
    }

    /// `forward_cached`, computing of the output layer only the rows `outputs` (the others
    /// are left at 0, each computed row is the same expression as in `forward_cached`): the
    /// loss of a transition needs the taken moves' values alone, and the output layer is the
    /// widest. The one-sample twin of `Minibatch::forward`, which is tested against it.
    pub fn forward_outputs(&self, x: &[f64], acts: &mut Vec<Vec<f64>>, outputs: Option<&[usize]>) {
        debug_assert_eq!(x.len(), self.inputs());
        let layers = self.sizes.len() - 1;
        // The buffers are reused between calls: every step of an agent makes a pass.
        acts.resize_with(layers + 1, Vec::new);
        acts[0].clear();
        acts[0].extend_from_slice(x);
        for l in 0..layers {
            let off = self.offsets[l];
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let w = &self.params[off..off + n_in * n_out];
            let b = &self.params[off + n_in * n_out..off + (n_in + 1) * n_out];
            let (done, rest) = acts.split_at_mut(l + 1);
            let (input, out) = (&done[l], &mut rest[0]);
            let z = |i: usize| b[i] + dot(&w[i * n_in..(i + 1) * n_in], input);
            out.clear();
            match outputs {
                Some(rows) if l + 1 == layers => {
                    out.resize(n_out, 0.0);
                    for &i in rows {
                        out[i] = z(i);
                    }
                }
                _ => {
                    out.resize(n_out, 0.0);
                    affine(w, b, input, out);
                    if l + 1 < layers {
                        out.iter_mut().for_each(|v| *v = v.max(0.0));
                    }
                }
            }
        }
    }

    /// Adds to `grad` the gradient of a loss with respect to the parameters, given the
    /// activations of `forward_cached` and the loss's gradient `dout` w.r.t. the output.
    pub fn backward(&self, acts: &[Vec<f64>], dout: &[f64], grad: &mut [f64]) {
        let mut scratch = (Vec::new(), Vec::new());
        self.backward_with(acts, dout, grad, &mut scratch);
    }

    /// `backward` with caller-owned scratch buffers: the one-sample pass the batched one of
    /// `minibatch` is tested against.
    /// Rows whose output error is exactly 0 are skipped: a DQN loss touches one output per
    /// branch, so the wide output layer costs almost nothing.
    pub fn backward_with(
        &self,
        acts: &[Vec<f64>],
        dout: &[f64],
        grad: &mut [f64],
        scratch: &mut (Vec<f64>, Vec<f64>),
    ) {
        let layers = self.sizes.len() - 1;
        let (delta, next) = scratch;
        delta.clear();
        delta.extend_from_slice(dout);
        for l in (0..layers).rev() {
            let (n_in, n_out, off) = (self.sizes[l], self.sizes[l + 1], self.offsets[l]);
            let input = &acts[l];
            let w = &self.params[off..off + n_in * n_out];
            if l > 0 {
                next.clear();
                next.resize(n_in, 0.0);
            }
            for (i, &d) in delta.iter().enumerate() {
                if d == 0.0 {
                    continue;
                }
                let row = &mut grad[off + i * n_in..off + (i + 1) * n_in];
                for (g, x) in row.iter_mut().zip(input) {
                    *g += d * x;
                }
                grad[off + n_in * n_out + i] += d;
                if l > 0 {
                    for (n, wij) in next.iter_mut().zip(&w[i * n_in..(i + 1) * n_in]) {
                        *n += wij * d;
                    }
                }
            }
            if l > 0 {
                // ReLU'(z) = 1 where the activation is positive (its output is max(z, 0)).
                for (n, x) in next.iter_mut().zip(input) {
                    if *x <= 0.0 {
                        *n = 0.0;
                    }
                }
                std::mem::swap(delta, next);
            }
        }
    }
}

/// Σ a·b in order from −0.0 (the `Sum` of f64), the sum every pass's output is.
#[inline(always)]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `out[i] = b[i] + dot(w[i], x)` for every row `i` of the row-major `w`, four rows at a
/// time: each row's sum is still taken in input order from the same start as `dot`'s
/// (`Sum` for f64 starts at −0.0), so the values are bit for bit `dot`'s, but four
/// independent chains of additions keep the adder busy where one chain waits on each sum.
fn affine(w: &[f64], b: &[f64], x: &[f64], out: &mut [f64]) {
    let n_in = x.len();
    let mut rows = w.chunks_exact(4 * n_in);
    let mut blocks = out.chunks_exact_mut(4);
    let mut i = 0;
    for (w4, o4) in (&mut rows).zip(&mut blocks) {
        let (w0, rest) = w4.split_at(n_in);
        let (w1, rest) = rest.split_at(n_in);
        let (w2, w3) = rest.split_at(n_in);
        let mut acc = [-0.0f64; 4];
        for k in 0..n_in {
            acc[0] += w0[k] * x[k];
            acc[1] += w1[k] * x[k];
            acc[2] += w2[k] * x[k];
            acc[3] += w3[k] * x[k];
        }
        for (j, o) in o4.iter_mut().enumerate() {
            *o = b[i + j] + acc[j];
        }
        i += 4;
    }
    let tail = blocks.into_remainder();
    for (o, row) in tail.iter_mut().zip(w[i * n_in..].chunks_exact(n_in)) {
        *o = b[i] + dot(row, x);
        i += 1;
    }
}

/// Adam (Kingma & Ba, 2015) with the usual β1 = 0.9, β2 = 0.999, ε = 1e-8; `lr` is the
/// step size (SPEC.md 10: 5e-5).
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    lr: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    const B1: f64 = 0.9;
    const B2: f64 = 0.999;
    const EPS: f64 = 1e-8;

    /// An optimiser for `n` parameters.
    pub fn new(n: usize, lr: f64) -> Self {
        Adam {
            lr,
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One descent step of `params` along `grad`.
    #[inline(always)]
    pub fn step(&mut self, params: &mut [f64], grad: &[f64]) {
        self.t += 1;
        let c1 = 1.0 - Self::B1.powi(self.t);
        let c2 = 1.0 - Self::B2.powi(self.t);
        // Zipped rather than indexed: no bounds checks, so the element-wise updates
        // vectorise; each element's arithmetic is the same expression in the same order.
        let moments = self.m.iter_mut().zip(self.v.iter_mut());
        for ((p, g), (m, v)) in params.iter_mut().zip(grad).zip(moments) {
            *m = Self::B1 * *m + (1.0 - Self::B1) * g;
            *v = Self::B2 * *v + (1.0 - Self::B2) * g * g;
            *p -= self.lr * (*m / c1) / ((*v / c2).sqrt() + Self::EPS);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

    fn loss_of(net: &Mlp, x: &[f64], target: &[f64]) -> f64 {
        net.forward(x)
            .iter()
            .zip(target)
            .map(|(o, t)| 0.5 * (o - t) * (o - t))
            .sum()
    }

    #[test]
    fn backprop_matches_finite_differences() {
        let mut rng = stream(1, "test-mlp", &[]);
        let mut net = Mlp::new(&[5, 16, 16, 27], 1.0, &mut rng);
        // Non-zero biases so that the check also covers them.
        for p in net.params_mut().iter_mut() {
            *p += rng.random_range(-0.1..0.1);
        }
        let x: Vec<f64> = (0..5).map(|_| rng.random_range(-1.0..1.0)).collect();
        let target: Vec<f64> = (0..27).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut acts = Vec::new();
        net.forward_cached(&x, &mut acts);
        let out = acts.last().cloned().unwrap();
        let dout: Vec<f64> = out.iter().zip(&target).map(|(o, t)| o - t).collect();
        let mut grad = vec![0.0; net.params().len()];
        net.backward(&acts, &dout, &mut grad);
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for (i, analytic) in grad.iter().enumerate() {
            let p0 = net.params()[i];
            net.params_mut()[i] = p0 + h;
            let up = loss_of(&net, &x, &target);
            net.params_mut()[i] = p0 - h;
            let down = loss_of(&net, &x, &target);
            net.params_mut()[i] = p0;
            let numeric = (up - down) / (2.0 * h);
            let rel = (numeric - analytic).abs() / numeric.abs().max(analytic.abs()).max(1e-8);
            worst = worst.max(rel);
        }
        assert!(worst < 1e-4, "worst relative gradient error {worst}");
    }

    #[test]
    fn adam_minimises_a_quadratic() {
        let mut p = vec![3.0, -2.0];
        let mut adam = Adam::new(2, 0.05);
        for _ in 0..2000 {
            let g = vec![2.0 * (p[0] - 1.0), 2.0 * (p[1] + 0.5)];
            adam.step(&mut p, &g);
        }
        assert!(
            (p[0] - 1.0).abs() < 1e-3 && (p[1] + 0.5).abs() < 1e-3,
            "{p:?}"
        );
    }
}
