//! The mini-batch passes of `Dqn::learn`: a batch of states forward through an `Mlp`, and the
//! loss's gradient back, laid out so that the batch vectorises.
//!
//! Every sample's arithmetic is that of the one-sample passes (`Mlp::forward_outputs`,
//! `Mlp::backward_with`), term for term and in the same order, so the numbers are bit for
//! bit the same (the tests check it, and `tests/integration/presets.rs` checks the committed
//! training); only the loops are reordered:
//! - Forward, the samples are the lanes: a layer's input is unit-major (`x[k · lanes + j]`
//!   for unit k of sample j), so one weight multiplies a run of samples while each sample's
//!   sum over the inputs still runs in input order from −0.0, like `dot`.
//! - Backward goes layer by layer over the whole batch instead of sample by sample. Each
//!   gradient element still adds its samples' terms in sample order, and each back-propagated
//!   error its rows' terms in row order. The one-sample pass skips rows whose error is
//!   exactly 0; here they are added: a term d·x with d = ±0 is ±0 (activations are finite),
//!   and adding ±0 to a sum that started at +0 changes nothing (such a sum is never −0), so
//!   the branch on the data is gone and the result is the same.

use super::mlp::{dot, Mlp};

/// Samples per block of the forward pass: four AVX2 registers of accumulators per weight row.
const LANES: usize = 16;

/// The buffers of one batch's passes, reused from one gradient step to the next.
#[derive(Debug, Clone, Default)]
pub struct Minibatch {
    /// Samples in the batch.
    count: usize,
    /// `count` rounded up to whole blocks of `LANES` (the unit-major row length).
    lanes: usize,
    /// The input of each layer, unit-major (`n_l × lanes`; padding lanes hold 0).
    unit_major: Vec<Vec<f64>>,
    /// The input of each layer, sample-major (`count × n_l`): the backward pass's view.
    sample_major: Vec<Vec<f64>>,
    /// The network's outputs, sample-major: `count × n_out`, or `count × rows` for the rows
    /// asked of `forward` in their order.
    out: Vec<f64>,
    /// Output width of `out`'s rows.
    width: usize,
    /// Whether the last `forward` asked for rows, so that `sample_major` holds every layer's
    /// input for `backward`.
    for_backward: bool,
    /// The error at a layer's output and at its input (sample-major).
    delta: Vec<f64>,
    next: Vec<f64>,
}

impl Minibatch {
    /// Forward pass of `inputs` (one state per sample) through `net`. With `rows`, only those
    /// outputs are computed: sample j's are `rows[j·r..(j + 1)·r]`, r = rows.len() / count,
    /// each in increasing order (a DQN loss needs the taken move of each branch); without,
    /// every output. The results are `outputs(j)`.
    #[inline(always)]
    pub fn forward<'a>(
        &mut self,
        net: &Mlp,
        inputs: impl ExactSizeIterator<Item = &'a [f64]>,
        rows: Option<&[usize]>,
    ) {
        let layers = net.layers();
        self.count = inputs.len();
        self.lanes = self.count.div_ceil(LANES) * LANES;
        self.unit_major.resize_with(layers, Vec::new);
        self.sample_major.resize_with(layers, Vec::new);
        let n0 = net.inputs();
        let x0 = &mut self.sample_major[0];
        x0.clear();
        for x in inputs {
            debug_assert_eq!(x.len(), n0);
            x0.extend_from_slice(x);
        }
        transpose(x0, self.count, n0, self.lanes, &mut self.unit_major[0]);
        // Only a pass that asks for rows is followed by `backward` and needs the layers'
        // inputs sample-major too; a pass for every output (over s') reads the last layer alone.
        self.for_backward = rows.is_some();
        for l in 0..layers - 1 {
            let (done, rest) = self.unit_major.split_at_mut(l + 1);
            affine_lanes(net, l, &done[l], self.lanes, true, &mut rest[0]);
            if self.for_backward {
                let (n, out) = (net.width(l + 1), &mut self.sample_major[l + 1]);
                back_transpose(&rest[0], self.count, n, self.lanes, out);
            }
        }
        match rows {
            Some(rows) => self.taken_outputs(net, rows),
            None => self.all_outputs(net),
        }
    }

    /// The outputs of sample j (every output, or the rows asked of `forward`).
    pub fn outputs(&self, j: usize) -> &[f64] {
        &self.out[j * self.width..(j + 1) * self.width]
    }

    /// `b[i] + dot(w[i], x)` for the asked rows: a different row per sample, so one dot per
    /// output, each the expression of `Mlp::forward_outputs`.
    #[inline(always)]
    fn taken_outputs(&mut self, net: &Mlp, rows: &[usize]) {
        let l = net.layers() - 1;
        let (w, b, n_in, _) = net.layer(l);
        self.width = rows.len() / self.count.max(1);
        let x = &self.sample_major[l];
        self.out.clear();
        for (j, r) in rows.chunks_exact(self.width.max(1)).enumerate() {
            let xj = &x[j * n_in..(j + 1) * n_in];
            self.out.extend(
                r.iter()
                    .map(|&i| b[i] + dot(&w[i * n_in..(i + 1) * n_in], xj)),
            );
        }
    }

    /// Every output of the last layer (no ReLU), sample-major.
    #[inline(always)]
    fn all_outputs(&mut self, net: &Mlp) {
        let l = net.layers() - 1;
        let n_out = net.outputs();
        let mut z = std::mem::take(&mut self.delta);
        affine_lanes(net, l, &self.unit_major[l], self.lanes, false, &mut z);
        back_transpose(&z, self.count, n_out, self.lanes, &mut self.out);
        self.delta = z;
        self.width = n_out;
    }

    /// Adds to `grad` the gradient of a loss whose derivative with respect to the asked
    /// outputs of the last `forward` (`rows`, as given to it) is `dout`; every other output's
    /// derivative is 0.
    #[inline(always)]
    pub fn backward(&mut self, net: &Mlp, rows: &[usize], dout: &[f64], grad: &mut [f64]) {
        assert!(
            self.for_backward,
            "backward follows a forward pass that asked for rows"
        );
        debug_assert_eq!(rows.len(), dout.len());
        let layers = net.layers();
        let r = self.width.max(1);
        let l = layers - 1;
        let (w, _, n_in, n_out) = net.layer(l);
        let off = net.offset(l);
        let x = &self.sample_major[l];
        // The output layer: only the asked rows have an error.
        self.delta.clear();
        self.delta.resize(self.count * n_in, 0.0);
        for j in 0..self.count {
            let xj = &x[j * n_in..(j + 1) * n_in];
            let back = &mut self.delta[j * n_in..(j + 1) * n_in];
            for (&i, &d) in rows[j * r..(j + 1) * r]
                .iter()
                .zip(&dout[j * r..(j + 1) * r])
            {
                let g = &mut grad[off + i * n_in..off + (i + 1) * n_in];
                g.iter_mut().zip(xj).for_each(|(g, x)| *g += d * x);
                grad[off + n_in * n_out + i] += d;
                let wi = &w[i * n_in..(i + 1) * n_in];
                back.iter_mut().zip(wi).for_each(|(n, w)| *n += w * d);
            }
            relu_mask(back, xj);
        }
        for l in (0..layers - 1).rev() {
            self.hidden_backward(net, l, grad);
        }
    }

    /// One hidden layer `l` over the batch: its error `delta` (at its output, sample-major)
    /// becomes weight and bias gradients and, below the first layer, the error at its input.
    #[inline(always)]
    fn hidden_backward(&mut self, net: &Mlp, l: usize, grad: &mut [f64]) {
        let (w, _, n_in, n_out) = net.layer(l);
        let off = net.offset(l);
        let x = &self.sample_major[l];
        let (gw, gb) = grad[off..].split_at_mut(n_in * n_out);
        let delta = &self.delta;
        for (i, g) in gw.chunks_exact_mut(n_in).enumerate() {
            add_weighted_rows(g, |j| delta[j * n_out + i], x, self.count);
        }
        // The biases' gradients are the errors summed over the samples (1·d = d exactly).
        add_weighted_rows(&mut gb[..n_out], |_| 1.0, delta, self.count);
        if l == 0 {
            return;
        }
        self.next.clear();
        self.next.resize(self.count * n_in, 0.0);
        for (j, back) in self.next.chunks_exact_mut(n_in).enumerate() {
            let d = &delta[j * n_out..(j + 1) * n_out];
            add_weighted_rows(back, |i| d[i], w, n_out);
            relu_mask(back, &x[j * n_in..(j + 1) * n_in]);
        }
        std::mem::swap(&mut self.delta, &mut self.next);
    }
}

/// `acc[k] += c(r) · rows[r][k]` for r in 0..count (row-major `rows`, rows of acc.len()):
/// each element adds its terms in row order, as the one-sample pass does sample by sample
/// (a gradient) or row by row (an error sent back). The elements go in blocks held in
/// registers across the rows, so there is no per-row loop set-up.
#[inline(always)]
fn add_weighted_rows(acc: &mut [f64], c: impl Fn(usize) -> f64, rows: &[f64], count: usize) {
    let n = acc.len();
    let mut k = 0;
    while k + 16 <= n {
        add_block::<16>(&mut acc[k..k + 16], &c, rows, n, k, count);
        k += 16;
    }
    while k + 4 <= n {
        add_block::<4>(&mut acc[k..k + 4], &c, rows, n, k, count);
        k += 4;
    }
    // The last one to three elements in one block, so that their sums run side by side.
    match n - k {
        3 => add_block::<3>(&mut acc[k..], &c, rows, n, k, count),
        2 => add_block::<2>(&mut acc[k..], &c, rows, n, k, count),
        1 => add_block::<1>(&mut acc[k..], &c, rows, n, k, count),
        _ => {}
    }
}

/// `add_weighted_rows` for the B elements from `k`.
#[inline(always)]
fn add_block<const B: usize>(
    acc: &mut [f64],
    c: &impl Fn(usize) -> f64,
    rows: &[f64],
    n: usize,
    k: usize,
    count: usize,
) {
    let mut a: [f64; B] = acc.try_into().expect("a block of B");
    for r in 0..count {
        let cr = c(r);
        let row: &[f64; B] = rows[r * n + k..r * n + k + B].try_into().expect("B values");
        for (a, x) in a.iter_mut().zip(row) {
            *a += cr * x;
        }
    }
    acc.copy_from_slice(&a);
}

/// ReLU'(z) = 1 where the activation is positive (its output is max(z, 0)).
#[inline(always)]
fn relu_mask(back: &mut [f64], act: &[f64]) {
    for (n, x) in back.iter_mut().zip(act) {
        if *x <= 0.0 {
            *n = 0.0;
        }
    }
}

/// `out[i][j] = b[i] + Σ_k w[i][k]·x[k][j]` (then ReLU when `relu`) for layer `l` over
/// unit-major `x`: the sum over k in order from −0.0, as `dot`, with the samples as lanes.
#[inline(always)]
fn affine_lanes(net: &Mlp, l: usize, x: &[f64], lanes: usize, relu: bool, out: &mut Vec<f64>) {
    let (w, b, n_in, n_out) = net.layer(l);
    out.clear();
    out.resize(n_out * lanes, 0.0);
    for (i, (o, &bi)) in out.chunks_exact_mut(lanes).zip(b).enumerate() {
        let wi = &w[i * n_in..(i + 1) * n_in];
        for (block, o) in o.chunks_exact_mut(LANES).enumerate() {
            let mut acc = [-0.0f64; LANES];
            for (k, &wik) in wi.iter().enumerate() {
                let xk = &x[k * lanes + block * LANES..][..LANES];
                for (a, xv) in acc.iter_mut().zip(xk) {
                    *a += wik * xv;
                }
            }
            for (o, a) in o.iter_mut().zip(acc) {
                let z = bi + a;
                *o = if relu { z.max(0.0) } else { z };
            }
        }
    }
}

/// Sample-major `count × n` into unit-major `n × lanes` (padding lanes 0).
#[inline(always)]
fn transpose(x: &[f64], count: usize, n: usize, lanes: usize, out: &mut Vec<f64>) {
    out.clear();
    out.resize(n * lanes, 0.0);
    for j in 0..count {
        for k in 0..n {
            out[k * lanes + j] = x[j * n + k];
        }
    }
}

/// Unit-major `n × lanes` into sample-major `count × n`.
#[inline(always)]
fn back_transpose(x: &[f64], count: usize, n: usize, lanes: usize, out: &mut Vec<f64>) {
    out.clear();
    out.resize(count * n, 0.0);
    for (k, unit) in x.chunks_exact(lanes).take(n).enumerate() {
        for (o, v) in out[k..].iter_mut().step_by(n).zip(&unit[..count]) {
            *o = *v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use rand::Rng;

    /// A 7-16-16-81 net with random biases and a batch of states in which some hidden
    /// units are dead for some samples (negative inputs), so both ReLU branches occur.
    fn case(count: usize) -> (Mlp, Vec<Vec<f64>>) {
        let mut rng = stream(3, "test-minibatch", &[]);
        let mut net = Mlp::new(&[7, 16, 16, 81], 1.0, &mut rng);
        for p in net.params_mut().iter_mut() {
            *p += rng.random_range(-0.1..0.1);
        }
        let states = (0..count)
            .map(|_| (0..7).map(|_| rng.random_range(-1.0..1.0)).collect())
            .collect();
        (net, states)
    }

    #[test]
    fn every_output_is_the_one_sample_pass_bit_for_bit() {
        for count in [1, 5, 16, 32, 37] {
            let (net, states) = case(count);
            let mut mb = Minibatch::default();
            mb.forward(&net, states.iter().map(|s| &s[..]), None);
            for (j, s) in states.iter().enumerate() {
                let one = net.forward(s);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(mb.outputs(j)), bits(&one), "sample {j} of {count}");
            }
        }
    }

    #[test]
    fn taken_outputs_and_gradient_are_the_one_sample_passes_bit_for_bit() {
        let count = 37;
        let (net, states) = case(count);
        let mut rng = stream(4, "test-minibatch", &[]);
        // Three branches of 27 moves, one taken per branch; a few errors exactly 0.
        let rows: Vec<usize> = (0..count * 3)
            .map(|e| (e % 3) * 27 + rng.random_range(0..27))
            .collect();
        let dout: Vec<f64> = (0..count * 3)
            .map(|e| {
                if e % 7 == 0 {
                    0.0
                } else {
                    rng.random_range(-1.0..1.0)
                }
            })
            .collect();
        let mut mb = Minibatch::default();
        mb.forward(&net, states.iter().map(|s| &s[..]), Some(&rows));
        let mut grad = vec![0.0; net.params().len()];
        mb.backward(&net, &rows, &dout, &mut grad);

        let mut want = vec![0.0; net.params().len()];
        let (mut acts, mut scratch) = (Vec::new(), (Vec::new(), Vec::new()));
        for (j, s) in states.iter().enumerate() {
            let r = &rows[j * 3..(j + 1) * 3];
            net.forward_outputs(s, &mut acts, Some(r));
            let q = acts.last().unwrap();
            for (c, &i) in r.iter().enumerate() {
                assert_eq!(mb.outputs(j)[c].to_bits(), q[i].to_bits(), "sample {j}");
            }
            let mut d = vec![0.0; 81];
            for (&i, &v) in r.iter().zip(&dout[j * 3..(j + 1) * 3]) {
                d[i] = v;
            }
            net.backward_with(&acts, &d, &mut want, &mut scratch);
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&grad), bits(&want));
        assert!(grad.iter().filter(|g| **g != 0.0).count() > grad.len() / 2);
    }
}
