//! A multilayer perceptron on faer with a hand-written backward pass.
//!
//! Layout: layer `l` maps `sizes[l]` inputs to `sizes[l + 1]` outputs; its weight matrix is
//! `out × in`, column-major (entry (o, i) at `o + i·out`), followed by its bias (`out` values) in one
//! flat parameter vector, so optimisers, soft updates and checks are single passes. Activations are
//! laid out features × batch, column-major (sample `b` is column `b`).

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::{Rng, RngExt};

use crate::kernels;

/// Layers with at most this many outputs use the hand-written thin kernels instead of faer's
/// general matmul (which is slow for 1–4 output rows).
pub const THIN_OUTPUTS: usize = 4;

/// The non-linearity after a layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// max(0, z).
    Relu,
    /// tanh(z), bounding outputs to (−1, 1).
    Tanh,
    /// The identity.
    Linear,
}

impl Activation {
    /// The lower-case name used in metadata files.
    pub fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
            Activation::Linear => "linear",
        }
    }
}

/// A fully connected network with per-layer activations.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    activations: Vec<Activation>,
    offsets: Vec<usize>,
    params: Vec<f32>,
}

/// Preallocated buffers for forward and backward passes of one [`Mlp`] shape up to a batch size.
#[derive(Clone, Debug)]
pub struct MlpWorkspace {
    sizes: Vec<usize>,
    capacity: usize,
    acts: Vec<Vec<f32>>,
    dz: [Vec<f32>; 2],
    wt: Vec<f32>,
    tmp: Vec<f32>,
}

fn gemm(dst: &mut [f32], m: usize, n: usize, accum: Accum, lhs: MatRef<'_, f32>, rhs: MatRef<'_, f32>) {
    let dst = MatMut::from_column_major_slice_mut(&mut dst[..m * n], m, n);
    matmul(dst, accum, lhs, rhs, 1.0f32, Par::Seq);
}

impl Mlp {
    /// A network with layer widths `sizes` (input first) and one activation per layer, all
    /// parameters zero. Returns `None` if a width is 0 or the lengths do not fit.
    pub fn new(sizes: &[usize], activations: &[Activation]) -> Option<Self> {
        if sizes.len() < 2 || activations.len() != sizes.len() - 1 || sizes.contains(&0) {
            return None;
        }
        let mut offsets = Vec::with_capacity(sizes.len());
        let mut n = 0;
        for w in sizes.windows(2) {
            offsets.push(n);
            n += w[0] * w[1] + w[1];
        }
        offsets.push(n);
        Some(Self { sizes: sizes.to_vec(), activations: activations.to_vec(), offsets, params: vec![0.0; n] })
    }

    /// DDPG's initialisation (Lillicrap et al. 2015, §7): weights and biases of every layer but the
    /// last U(±1/√fan_in), of the last layer U(±`final_bound`) (3e-3 in the paper).
    pub fn init_uniform(&mut self, rng: &mut dyn Rng, final_bound: f32) {
        let last = self.n_layers() - 1;
        for l in 0..self.n_layers() {
            let bound = if l == last { final_bound } else { 1.0 / (self.sizes[l] as f32).sqrt() };
            let (a, b) = (self.offsets[l], self.offsets[l + 1]);
            for p in &mut self.params[a..b] {
                let u: f32 = rng.random();
                *p = (2.0 * u - 1.0) * bound;
            }
        }
    }

    /// Layer widths, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Activation of each layer.
    pub fn activations(&self) -> &[Activation] {
        &self.activations
    }

    /// Number of (weight, bias) layers.
    pub fn n_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// All parameters, layer by layer: weights (out × in, column-major) then biases.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// Mutable access to all parameters (same layout as [`Mlp::params`]).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// Range of layer `l`'s weights in [`Mlp::params`].
    pub fn weight_range(&self, l: usize) -> std::ops::Range<usize> {
        let a = self.offsets[l];
        a..a + self.sizes[l] * self.sizes[l + 1]
    }

    /// Range of layer `l`'s biases in [`Mlp::params`].
    pub fn bias_range(&self, l: usize) -> std::ops::Range<usize> {
        self.weight_range(l).end..self.offsets[l + 1]
    }

    /// Names the parameter at flat index `i`: (layer, "weight" or "bias", index within that tensor).
    pub fn locate(&self, i: usize) -> (usize, &'static str, usize) {
        let l = self.offsets.partition_point(|&o| o <= i).saturating_sub(1).min(self.n_layers() - 1);
        let w = self.weight_range(l);
        if i < w.end { (l, "weight", i - w.start) } else { (l, "bias", i - w.end) }
    }

    /// Multiply-adds of one forward pass per sample (Σ in·out).
    pub fn macs_per_sample(&self) -> usize {
        self.sizes.windows(2).map(|w| w[0] * w[1]).sum()
    }

    /// A workspace for batches of up to `capacity` samples.
    pub fn workspace(&self, capacity: usize) -> MlpWorkspace {
        let max = self.sizes.iter().copied().max().unwrap_or(0);
        let thin = self.sizes.windows(2).filter(|w| w[1] <= THIN_OUTPUTS).map(|w| w[0] * w[1]).max();
        MlpWorkspace {
            sizes: self.sizes.clone(),
            capacity,
            acts: self.sizes.iter().map(|&s| vec![0.0; s * capacity]).collect(),
            dz: [vec![0.0; max * capacity], vec![0.0; max * capacity]],
            wt: vec![0.0; thin.unwrap_or(0)],
            tmp: vec![0.0; thin.unwrap_or(0)],
        }
    }

    /// Forward pass over the first `batch` columns of `ws.input_mut(batch)`; the result is in
    /// `ws.output(batch)` and every layer's output stays in `ws` for [`Mlp::backward`].
    ///
    /// # Panics
    /// If `ws` was made for another shape or `batch` exceeds its capacity.
    pub fn forward(&self, ws: &mut MlpWorkspace, batch: usize) {
        assert!(ws.sizes == self.sizes && batch <= ws.capacity, "workspace does not fit");
        for l in 0..self.n_layers() {
            let (inp, out) = (self.sizes[l], self.sizes[l + 1]);
            let (lo, hi) = ws.acts.split_at_mut(l + 1);
            let x = &lo[l][..inp * batch];
            let z = &mut hi[0][..out * batch];
            let w = &self.params[self.weight_range(l)];
            if out <= THIN_OUTPUTS {
                let wt = &mut ws.wt[..inp * out];
                kernels::transpose(w, out, inp, wt);
                kernels::dots(wt, inp, out, x, batch, z, false);
            } else {
                let wm = MatRef::from_column_major_slice(w, out, inp);
                let xm = MatRef::from_column_major_slice(x, inp, batch);
                gemm(z, out, batch, Accum::Replace, wm, xm);
            }
            let bias = &self.params[self.bias_range(l)];
            match self.activations[l] {
                Activation::Relu => kernels::add_bias_relu(z, bias),
                Activation::Tanh => {
                    kernels::add_bias(z, bias);
                    z.iter_mut().for_each(|v| *v = v.tanh());
                }
                Activation::Linear => kernels::add_bias(z, bias),
            }
        }
    }

    /// Backward pass for the last [`Mlp::forward`] on `ws` (the parameters must not have changed
    /// since). The caller writes dL/d(output) into `ws.output_grad_mut(batch)` first.
    ///
    /// `grad` (same layout as [`Mlp::params`]) receives dL/dθ, replacing its contents; `None` skips
    /// the weight gradients. `input_grad = Some((rows, out))` writes dL/dx for input rows
    /// `rows.start..rows.end` into `out` (len(rows) × batch, column-major).
    ///
    /// # Panics
    /// If buffers have the wrong sizes.
    pub fn backward(
        &self,
        ws: &mut MlpWorkspace,
        batch: usize,
        mut grad: Option<&mut [f32]>,
        input_grad: Option<(std::ops::Range<usize>, &mut [f32])>,
    ) {
        assert!(ws.sizes == self.sizes && batch <= ws.capacity, "workspace does not fit");
        let n = self.n_layers();
        let mut cur = 0;
        {
            let out = self.output_dim();
            let dz = &mut ws.dz[0][..out * batch];
            let a = &ws.acts[n][..out * batch];
            match self.activations[n - 1] {
                Activation::Relu => kernels::relu_backward(dz, a),
                Activation::Tanh => kernels::tanh_backward(dz, a),
                Activation::Linear => {}
            }
        }
        let mut input_grad = input_grad;
        for l in (0..n).rev() {
            let (inp, out) = (self.sizes[l], self.sizes[l + 1]);
            let [d0, d1] = &mut ws.dz;
            let (dzl, dx) = if cur == 0 { (&*d0, d1) } else { (&*d1, d0) };
            let dzl = &dzl[..out * batch];
            let x = &ws.acts[l][..inp * batch];
            let w = &self.params[self.weight_range(l)];
            let thin = out <= THIN_OUTPUTS;
            if thin {
                kernels::transpose(w, out, inp, &mut ws.wt[..inp * out]);
            }
            if let Some(g) = grad.as_deref_mut() {
                let (wr, br) = (self.weight_range(l), self.bias_range(l));
                if thin {
                    kernels::thin_weight_grad(dzl, x, out, inp, batch, &mut ws.tmp, &mut g[wr]);
                } else {
                    let dzm = MatRef::from_column_major_slice(dzl, out, batch);
                    let xt = MatRef::from_column_major_slice(x, inp, batch).transpose();
                    gemm(&mut g[wr], out, inp, Accum::Replace, dzm, xt);
                }
                kernels::row_sums(dzl, out, &mut g[br]);
            }
            if l > 0 {
                let dx = &mut dx[..inp * batch];
                if thin {
                    kernels::thin_input_grad(&ws.wt[..inp * out], dzl, out, inp, batch, dx);
                } else {
                    let wt = MatRef::from_column_major_slice(w, out, inp).transpose();
                    let dzm = MatRef::from_column_major_slice(dzl, out, batch);
                    gemm(dx, inp, batch, Accum::Replace, wt, dzm);
                }
                let a = &ws.acts[l][..inp * batch];
                match self.activations[l - 1] {
                    Activation::Relu => kernels::relu_backward(dx, a),
                    Activation::Tanh => kernels::tanh_backward(dx, a),
                    Activation::Linear => {}
                }
                cur = 1 - cur;
            } else if let Some((rows, out_buf)) = input_grad.take() {
                let r = rows.len();
                let cols = &w[rows.start * out..rows.end * out];
                kernels::dots(cols, out, r, dzl, batch, &mut out_buf[..r * batch], false);
            }
        }
    }
}

impl MlpWorkspace {
    /// Largest batch this workspace takes.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The input block (input_dim × batch, column-major) to fill before [`Mlp::forward`].
    pub fn input_mut(&mut self, batch: usize) -> &mut [f32] {
        &mut self.acts[0][..self.sizes[0] * batch]
    }

    /// The input block as last written.
    pub fn input(&self, batch: usize) -> &[f32] {
        &self.acts[0][..self.sizes[0] * batch]
    }

    /// The output of the last forward pass (output_dim × batch).
    pub fn output(&self, batch: usize) -> &[f32] {
        let l = self.sizes.len() - 1;
        &self.acts[l][..self.sizes[l] * batch]
    }

    /// Output of layer `l` (0-based) of the last forward pass.
    pub fn layer_output(&self, l: usize, batch: usize) -> &[f32] {
        &self.acts[l + 1][..self.sizes[l + 1] * batch]
    }

    /// The output of the last forward pass and the buffer for dL/d(output), together.
    pub fn output_and_grad_mut(&mut self, batch: usize) -> (&[f32], &mut [f32]) {
        let l = self.sizes.len() - 1;
        let n = self.sizes[l] * batch;
        (&self.acts[l][..n], &mut self.dz[0][..n])
    }

    /// Where to write dL/d(output) (output_dim × batch) before [`Mlp::backward`].
    pub fn output_grad_mut(&mut self, batch: usize) -> &mut [f32] {
        let out = self.sizes[self.sizes.len() - 1];
        &mut self.dz[0][..out * batch]
    }
}
