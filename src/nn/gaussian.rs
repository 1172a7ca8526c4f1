//! A diagonal Gaussian policy head with a learned, state-independent log standard
//! deviation: π(a|s) = N(μ(s), diag(σ²)), σ = exp(log_std).

use super::scalar::Scalar;

#[derive(Clone, Debug, PartialEq)]
pub struct GaussianHead<T> {
    pub log_std: Vec<T>,
}

/// ½ log(2π)
const HALF_LOG_2PI: f64 = 0.918_938_533_204_672_7;

impl<T: Scalar> GaussianHead<T> {
    pub fn new(dim: usize, init_std: f64) -> Self {
        GaussianHead {
            log_std: vec![T::from(init_std.ln()).expect("f64 converts"); dim],
        }
    }

    pub fn dim(&self) -> usize {
        self.log_std.len()
    }

    /// log π(a) for one sample given its mean.
    pub fn log_prob(&self, mean: &[T], a: &[T]) -> T {
        let h = T::from(HALF_LOG_2PI).expect("f64 converts");
        let half = T::from(0.5).expect("f64 converts");
        (0..self.dim())
            .map(|i| {
                let z = (a[i] - mean[i]) / self.log_std[i].exp();
                -half * z * z - self.log_std[i] - h
            })
            .sum()
    }

    /// Entropy of the distribution (the same for every state): Σ (log σ + ½ log(2πe)).
    pub fn entropy(&self) -> T {
        let c = T::from(HALF_LOG_2PI + 0.5).expect("f64 converts");
        self.log_std.iter().map(|&l| l + c).sum()
    }

    /// Gradients of log π(a) for one sample: adds ∂/∂μ into `d_mean` (scaled by `scale`)
    /// and ∂/∂log σ into `d_log_std` (scaled by `scale`).
    pub fn log_prob_grad(
        &self,
        mean: &[T],
        a: &[T],
        scale: T,
        d_mean: &mut [T],
        d_log_std: &mut [T],
    ) {
        for i in 0..self.dim() {
            let inv_std = (-self.log_std[i]).exp();
            let z = (a[i] - mean[i]) * inv_std;
            // ∂/∂μ = z/σ ; ∂/∂log σ = z² − 1
            d_mean[i] += scale * z * inv_std;
            d_log_std[i] += scale * (z * z - T::one());
        }
    }

    /// Clamps every σ to at most `std_max` (a projection of log σ onto (−∞, ln std_max]).
    pub fn bound_std(&mut self, std_max: f64) {
        let cap = T::from(std_max.ln()).expect("f64 converts");
        self.log_std.iter_mut().for_each(|l| *l = l.min(cap));
    }

    /// A sample μ + σ·ε for standard-normal `eps`.
    pub fn sample(&self, mean: &[T], eps: &[T], out: &mut [T]) {
        for i in 0..self.dim() {
            out[i] = mean[i] + self.log_std[i].exp() * eps[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bound_std_clamps_only_the_wider_sigmas() {
        let mut h = GaussianHead::<f64> {
            log_std: vec![1.0f64.ln(), 0.2f64.ln(), 0.5f64.ln()],
        };
        h.bound_std(0.5);
        let std: Vec<f64> = h.log_std.iter().map(|l| l.exp()).collect();
        assert!((std[0] - 0.5).abs() < 1e-12, "{std:?}");
        assert!((std[1] - 0.2).abs() < 1e-12, "{std:?}");
        assert!((std[2] - 0.5).abs() < 1e-12, "{std:?}");
    }
}
