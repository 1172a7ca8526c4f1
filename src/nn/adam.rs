//! Adam (Kingma & Ba) over a fixed list of parameter buffers.

use super::scalar::Scalar;

#[derive(Clone, Debug, PartialEq)]
pub struct Adam<T> {
    pub lr: T,
    pub beta1: T,
    pub beta2: T,
    pub eps: T,
    /// Steps taken.
    pub t: u64,
    /// First and second moment per buffer.
    pub m: Vec<Vec<T>>,
    pub v: Vec<Vec<T>>,
}

impl<T: Scalar> Adam<T> {
    /// PyTorch's defaults: β = (0.9, 0.999), ε = 1e-8; one moment buffer per parameter buffer.
    pub fn new(lr: T, sizes: &[usize]) -> Self {
        let c = |v: f64| T::from(v).expect("f64 converts");
        Adam {
            lr,
            beta1: c(0.9),
            beta2: c(0.999),
            eps: c(1e-8),
            t: 0,
            m: sizes.iter().map(|&n| vec![T::zero(); n]).collect(),
            v: sizes.iter().map(|&n| vec![T::zero(); n]).collect(),
        }
    }

    /// One update of `params` with `grads` (same order and sizes as at construction).
    pub fn step(&mut self, params: &mut [&mut [T]], grads: &[&[T]]) {
        assert_eq!(params.len(), self.m.len(), "Adam: parameter buffers");
        assert_eq!(grads.len(), self.m.len(), "Adam: gradient buffers");
        self.t += 1;
        let one = T::one();
        let t = self.t as i32;
        let bc1 = one - self.beta1.powi(t);
        let bc2 = one - self.beta2.powi(t);
        let step = self.lr / bc1;
        for (k, (p, g)) in params.iter_mut().zip(grads).enumerate() {
            assert_eq!(p.len(), g.len(), "Adam: buffer {k} size");
            let (m, v) = (&mut self.m[k], &mut self.v[k]);
            for i in 0..p.len() {
                m[i] = self.beta1 * m[i] + (one - self.beta1) * g[i];
                v[i] = self.beta2 * v[i] + (one - self.beta2) * g[i] * g[i];
                p[i] -= step * m[i] / ((v[i] / bc2).sqrt() + self.eps);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_each_parameter_by_lr_against_its_gradient() {
        // With bias correction, Adam's first step is −lr·sign(g) (up to ε).
        let mut adam = Adam::<f64>::new(0.01, &[3]);
        let mut p = vec![1.0, 2.0, 3.0];
        adam.step(&mut [p.as_mut_slice()], &[&[0.5, -2.0, 1e-3]]);
        assert!((p[0] - 0.99).abs() < 1e-6);
        assert!((p[1] - 2.01).abs() < 1e-6);
        assert!((p[2] - 2.99).abs() < 1e-5);
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut adam = Adam::<f64>::new(0.1, &[2]);
        let mut p = vec![3.0, -4.0];
        for _ in 0..500 {
            let g = [2.0 * (p[0] - 1.0), 2.0 * (p[1] + 2.0)];
            adam.step(&mut [p.as_mut_slice()], &[&g]);
        }
        assert!(
            (p[0] - 1.0).abs() < 1e-3 && (p[1] + 2.0).abs() < 1e-3,
            "{p:?}"
        );
    }
}
