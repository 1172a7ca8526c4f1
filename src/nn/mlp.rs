//! A multilayer perceptron with hand-written forward and backward passes. Parameters and
//! activations are flat column-major buffers viewed as faer matrices for the products.
//!
//! Layout: a batch is a (features × batch) column-major matrix, one sample per column, so a
//! row-major N × obs_dim observation buffer is already a batch. Layer k computes
//! Y = W X + b 1ᵀ with W (out × in); hidden layers apply the activation, the last is linear.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::Rng;

use super::Scalar;

/// Hidden-layer nonlinearity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    Elu,
    Tanh,
}

impl Activation {
    #[inline]
    fn f<T: Scalar>(self, x: T) -> T {
        match self {
            Activation::Elu => {
                if x > T::zero() {
                    x
                } else {
                    x.exp_m1()
                }
            }
            Activation::Tanh => x.tanh(),
        }
    }

    /// Derivative from the output y = f(x) (and x for ELU's branch).
    #[inline]
    fn df<T: Scalar>(self, x: T, y: T) -> T {
        match self {
            Activation::Elu => {
                if x > T::zero() {
                    T::one()
                } else {
                    y + T::one()
                }
            }
            Activation::Tanh => T::one() - y * y,
        }
    }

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
            gemm(
                MatMut::from_column_major_slice_mut(&mut y, l.n_out, batch),
                Accum::Add,
                l.w_ref(),
                MatRef::from_column_major_slice(&cache.inputs[k], l.n_in, batch),
                par,
            );
            if last {
                cache.out = y;
            } else {
                let next = &mut cache.inputs[k + 1];
                next.clear();
                next.extend(y.iter().map(|&v| self.activation.f(v)));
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
                for ((dv, &x), &y) in delta_next.iter_mut().zip(pre).zip(post) {
                    *dv *= self.activation.df(x, y);
                }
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
