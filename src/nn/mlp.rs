//! A multilayer perceptron with hand-written forward and backward passes. Parameters and
//! activations are flat column-major buffers viewed as faer matrices for the products.
//!
//! Layout: a batch is a (features × batch) column-major matrix, one sample per column, so a
//! row-major N × obs_dim observation buffer is already a batch. Layer k computes
//! Y = W X + b 1ᵀ with W (out × in); hidden layers apply the activation, the last is linear.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::Rng;

use super::scalar::Scalar;

/// Hidden-layer nonlinearity, spelt in configs and policy files by [`Activation::name`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    Elu,
    Tanh,
}

impl Activation {
    /// y = f(x) elementwise.
    fn apply<T: Scalar>(self, x: &[T], y: &mut [T]) {
        match self {
            Activation::Elu => T::elu_slice(x, y),
            Activation::Tanh => {
                for (y, &x) in y.iter_mut().zip(x) {
                    *y = x.tanh();
                }
            }
        }
    }

    /// d ← d·f'(x) given x and y = f(x).
    fn backward<T: Scalar>(self, x: &[T], y: &[T], d: &mut [T]) {
        match self {
            Activation::Elu => T::elu_backward_slice(x, y, d),
            Activation::Tanh => {
                for (d, &y) in d.iter_mut().zip(y) {
                    *d *= T::one() - y * y;
                }
            }
        }
    }

    /// Every activation; its [`Activation::name`] is how configs and checkpoints spell it.
    pub const ALL: [Activation; 2] = [Activation::Elu, Activation::Tanh];

    pub fn name(self) -> &'static str {
        match self {
            Activation::Elu => "elu",
            Activation::Tanh => "tanh",
        }
    }
}

/// A dense layer: W (n_out × n_in, column-major) and b (n_out).
#[derive(Clone, Debug, PartialEq)]
pub struct Linear<T> {
    pub n_in: usize,
    pub n_out: usize,
    pub w: Vec<T>,
    pub b: Vec<T>,
}

impl<T: Scalar> Linear<T> {
    /// PyTorch's default initialisation: W, b ~ U(−1/√n_in, 1/√n_in).
    pub fn new(n_in: usize, n_out: usize, rng: &mut impl Rng) -> Self {
        let k = 1.0 / (n_in as f64).sqrt();
        let mut u = || T::from(rng.random_range(-k..k)).expect("f64 converts");
        Linear {
            n_in,
            n_out,
            w: (0..n_in * n_out).map(|_| u()).collect(),
            b: (0..n_out).map(|_| u()).collect(),
        }
    }

    pub fn w_ref(&self) -> MatRef<'_, T> {
        MatRef::from_column_major_slice(&self.w, self.n_out, self.n_in)
    }
}

/// The MLP's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp<T> {
    pub layers: Vec<Linear<T>>,
    pub activation: Activation,
}

/// Gradients with the MLP's shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpGrad<T> {
    pub w: Vec<Vec<T>>,
    pub b: Vec<Vec<T>>,
}

/// What the forward pass keeps for the backward pass: each layer's input and output.
#[derive(Clone, Debug, Default)]
pub struct MlpCache<T> {
    batch: usize,
    /// inputs[k]: input of layer k (n_in × batch); inputs[0] is a copy of x.
    inputs: Vec<Vec<T>>,
    /// pre[k]: W x + b of hidden layer k (before the activation).
    pre: Vec<Vec<T>>,
    /// Output of the last layer (n_out × batch).
    pub out: Vec<T>,
    /// Scratch for the backward pass.
    delta: Vec<T>,
    delta_next: Vec<T>,
}

/// Elements per parallel chunk of the elementwise loops.
const CHUNK: usize = 1 << 15;

/// Runs `f` over matching chunks of `x` and `y`, in parallel when `par` asks for it.
fn for_chunks<T: Scalar>(par: Par, x: &[T], y: &mut [T], f: impl Fn(&[T], &mut [T]) + Sync) {
    use rayon::prelude::*;
    if matches!(par, Par::Rayon(_)) && x.len() > CHUNK {
        x.par_chunks(CHUNK)
            .zip(y.par_chunks_mut(CHUNK))
            .for_each(|(x, y)| f(x, y));
    } else {
        f(x, y);
    }
}

/// The same over three slices, the third written.
fn for_chunks3<T: Scalar>(
    par: Par,
    a: &[T],
    b: &[T],
    y: &mut [T],
    f: impl Fn(&[T], &[T], &mut [T]) + Sync,
) {
    use rayon::prelude::*;
    if matches!(par, Par::Rayon(_)) && a.len() > CHUNK {
        a.par_chunks(CHUNK)
            .zip(b.par_chunks(CHUNK))
            .zip(y.par_chunks_mut(CHUNK))
            .for_each(|((a, b), y)| f(a, b, y));
    } else {
        f(a, b, y);
    }
}

fn gemm<T: Scalar>(dst: MatMut<'_, T>, acc: Accum, a: MatRef<'_, T>, b: MatRef<'_, T>, par: Par) {
    matmul(dst, acc, a, b, T::one(), par);
}

impl<T: Scalar> Mlp<T> {
    /// Layer sizes `[in, h1, …, out]`.
    pub fn new(sizes: &[usize], activation: Activation, rng: &mut impl Rng) -> Self {
        assert!(sizes.len() >= 2, "an MLP needs an input and an output size");
        Mlp {
            layers: sizes
                .windows(2)
                .map(|s| Linear::new(s[0], s[1], rng))
                .collect(),
            activation,
        }
    }

    pub fn n_in(&self) -> usize {
        self.layers[0].n_in
    }

    pub fn n_out(&self) -> usize {
        self.layers.last().expect("at least one layer").n_out
    }

    /// `[in, h1, …, out]`.
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.n_in()];
        s.extend(self.layers.iter().map(|l| l.n_out));
        s
    }

    pub fn num_params(&self) -> usize {
        self.layers.iter().map(|l| l.w.len() + l.b.len()).sum()
    }

    pub fn zero_grad(&self) -> MlpGrad<T> {
        MlpGrad {
            w: self
                .layers
                .iter()
                .map(|l| vec![T::zero(); l.w.len()])
                .collect(),
            b: self
                .layers
                .iter()
                .map(|l| vec![T::zero(); l.b.len()])
                .collect(),
        }
    }

    /// Forward pass of a batch `x` (n_in × batch, column-major); the output is `cache.out`.
    pub fn forward(&self, x: &[T], batch: usize, cache: &mut MlpCache<T>, par: Par) {
        assert_eq!(x.len(), self.n_in() * batch, "input is n_in × batch");
        let n = self.layers.len();
        cache.batch = batch;
        cache.inputs.resize_with(n, Vec::new);
        cache.pre.resize_with(n.saturating_sub(1), Vec::new);
        cache.inputs[0].clear();
        cache.inputs[0].extend_from_slice(x);
        for (k, l) in self.layers.iter().enumerate() {
            let last = k + 1 == n;
            let mut y = std::mem::take(if last {
                &mut cache.out
            } else {
                &mut cache.pre[k]
            });
            y.resize(l.n_out * batch, T::zero());
            for c in 0..batch {
                y[c * l.n_out..(c + 1) * l.n_out].copy_from_slice(&l.b);
            }
            if batch == 1 {
                T::gemv_acc(&l.w, &cache.inputs[k], &mut y);
            } else {
                gemm(
                    MatMut::from_column_major_slice_mut(&mut y, l.n_out, batch),
                    Accum::Add,
                    l.w_ref(),
                    MatRef::from_column_major_slice(&cache.inputs[k], l.n_in, batch),
                    par,
                );
            }
            if last {
                cache.out = y;
            } else {
                let next = &mut cache.inputs[k + 1];
                next.resize(y.len(), T::zero());
                for_chunks(par, &y, next, |x, out| self.activation.apply(x, out));
                cache.pre[k] = y;
            }
        }
    }

    /// Backward pass for dL/d(out) = `d_out` (n_out × batch): accumulates into `grad` and,
    /// if asked, writes dL/dx into `d_in` (n_in × batch).
    pub fn backward(
        &self,
        cache: &mut MlpCache<T>,
        d_out: &[T],
        grad: &mut MlpGrad<T>,
        d_in: Option<&mut Vec<T>>,
        par: Par,
    ) {
        let batch = cache.batch;
        assert_eq!(d_out.len(), self.n_out() * batch, "d_out is n_out × batch");
        let mut delta = std::mem::take(&mut cache.delta);
        let mut delta_next = std::mem::take(&mut cache.delta_next);
        delta.clear();
        delta.extend_from_slice(d_out);
        for k in (0..self.layers.len()).rev() {
            let l = &self.layers[k];
            let d = MatRef::from_column_major_slice(&delta, l.n_out, batch);
            // dW += δ xᵀ, db += Σ_columns δ
            gemm(
                MatMut::from_column_major_slice_mut(&mut grad.w[k], l.n_out, l.n_in),
                Accum::Add,
                d,
                MatRef::from_column_major_slice(&cache.inputs[k], l.n_in, batch).transpose(),
                par,
            );
            for c in 0..batch {
                for (g, v) in grad.b[k]
                    .iter_mut()
                    .zip(&delta[c * l.n_out..(c + 1) * l.n_out])
                {
                    *g += *v;
                }
            }
            if k == 0 && d_in.is_none() {
                break;
            }
            // δ_prev = Wᵀ δ, then through the activation of layer k−1.
            delta_next.resize(l.n_in * batch, T::zero());
            gemm(
                MatMut::from_column_major_slice_mut(&mut delta_next, l.n_in, batch),
                Accum::Replace,
                l.w_ref().transpose(),
                d,
                par,
            );
            if k > 0 {
                let (pre, post) = (&cache.pre[k - 1], &cache.inputs[k]);
                let act = self.activation;
                for_chunks3(par, pre, post, &mut delta_next, |pre, post, d| {
                    act.backward(pre, post, d)
                });
            }
            std::mem::swap(&mut delta, &mut delta_next);
        }
        if let Some(d_in) = d_in {
            d_in.clear();
            d_in.extend_from_slice(&delta);
        }
        cache.delta = delta;
        cache.delta_next = delta_next;
    }

    /// Every parameter buffer in a fixed order (W0, b0, W1, b1, …).
    pub fn params(&self) -> Vec<&[T]> {
        self.layers
            .iter()
            .flat_map(|l| [l.w.as_slice(), l.b.as_slice()])
            .collect()
    }

    pub fn params_mut(&mut self) -> Vec<&mut [T]> {
        self.layers
            .iter_mut()
            .flat_map(|l| [l.w.as_mut_slice(), l.b.as_mut_slice()])
            .collect()
    }
}

impl<T: Scalar> MlpGrad<T> {
    /// Buffers in the same order as [`Mlp::params`].
    pub fn bufs(&self) -> Vec<&[T]> {
        self.w
            .iter()
            .zip(&self.b)
            .flat_map(|(w, b)| [w.as_slice(), b.as_slice()])
            .collect()
    }

    pub fn bufs_mut(&mut self) -> Vec<&mut [T]> {
        self.w
            .iter_mut()
            .zip(self.b.iter_mut())
            .flat_map(|(w, b)| [w.as_mut_slice(), b.as_mut_slice()])
            .collect()
    }

    pub fn zero(&mut self) {
        for b in self.bufs_mut() {
            b.iter_mut().for_each(|v| *v = T::zero());
        }
    }
}
