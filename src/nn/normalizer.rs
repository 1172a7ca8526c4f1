//! Running mean and variance of the observations (Chan et al.'s parallel update), used to
//! normalise them: x̃ = clip((x − μ)/√(σ² + ε), ±clip). Saved with the policy.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    /// Samples seen.
    pub count: f64,
    pub eps: f64,
    pub clip: f64,
}

impl Normalizer {
    pub fn new(dim: usize) -> Self {
        Normalizer {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 0.0,
            eps: 1e-8,
            clip: 5.0,
        }
    }

    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Folds in a batch of `n` samples, row-major n × dim.
    pub fn update(&mut self, batch: &[f32]) {
        let d = self.dim();
        let n = batch.len() / d;
        if n == 0 {
            return;
        }
        let mut bmean = vec![0.0f64; d];
        for row in batch.chunks_exact(d) {
            for (m, &x) in bmean.iter_mut().zip(row) {
                *m += x as f64;
            }
        }
        bmean.iter_mut().for_each(|m| *m /= n as f64);
        let mut bvar = vec![0.0f64; d];
        for row in batch.chunks_exact(d) {
            for ((v, &x), m) in bvar.iter_mut().zip(row).zip(&bmean) {
                *v += (x as f64 - m).powi(2);
            }
        }
        bvar.iter_mut().for_each(|v| *v /= n as f64);
        let (na, nb) = (self.count, n as f64);
        let total = na + nb;
        for i in 0..d {
            let delta = bmean[i] - self.mean[i];
            let m2 = self.var[i] * na + bvar[i] * nb + delta * delta * na * nb / total;
            self.mean[i] += delta * nb / total;
            self.var[i] = m2 / total;
        }
        self.count = total;
    }

    /// Normalises a row-major n × dim buffer into `out`.
    pub fn apply(&self, x: &[f32], out: &mut [f32]) {
        let d = self.dim();
        assert_eq!(x.len(), out.len());
        for (xr, or) in x.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            for i in 0..d {
                let z = (xr[i] as f64 - self.mean[i]) / (self.var[i] + self.eps).sqrt();
                or[i] = z.clamp(-self.clip, self.clip) as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_equal_the_statistics_of_all_samples() {
        let data: Vec<f32> = (0..300)
            .map(|k| ((k * 37) % 101) as f32 * 0.1 - 3.0)
            .collect();
        let mut n = Normalizer::new(3);
        n.update(&data[..90]);
        n.update(&data[90..210]);
        n.update(&data[210..]);
        for i in 0..3 {
            let col: Vec<f64> = data.iter().skip(i).step_by(3).map(|&v| v as f64).collect();
            let mean = col.iter().sum::<f64>() / col.len() as f64;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / col.len() as f64;
            assert!((n.mean[i] - mean).abs() < 1e-9 && (n.var[i] - var).abs() < 1e-9);
        }
        let mut out = vec![0.0; 3];
        n.apply(&[n.mean[0] as f32, 1e9, -1e9], &mut out);
        assert!(out[0].abs() < 1e-6 && out[1] == 5.0 && out[2] == -5.0);
    }
}
