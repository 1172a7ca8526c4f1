//! What the policy's RG outputs did over one rollout: their mean, their σ, and how often
//! they sat at a bound of the frequency map, where the clip absorbs both the output and its
//! exploration noise (`rhythm::output_at_bound`). Logged per iteration (metrics.csv and
//! TensorBoard, group `rg`) to see whether the RG is modulated or driven against a bound.

use std::ops::Range;

use super::Rollout;
use crate::rhythm::output_at_bound;

/// The RG outputs over one rollout; every figure is NaN for a mode without an RG.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RgOutputStats {
    /// Mean of the policy's means μ over the RG outputs and the rollout's samples.
    pub mean: f64,
    /// Mean σ of the RG outputs while the rollout was collected (state-independent).
    pub std: f64,
    /// Share of the sampled RG outputs (what the environments ran) at a bound.
    pub bound_share: f64,
    /// Share of the means μ at a bound: what the deterministic policy would run.
    pub mean_bound_share: f64,
    /// Share of the means μ at the upper bound (pinned at f_max); the rest of
    /// `mean_bound_share` is parked at f_min.
    pub mean_high_share: f64,
}

impl RgOutputStats {
    /// The stats of `buf`'s actions, means and σ in the action columns `rg`.
    pub fn of(buf: &Rollout, rg: Range<usize>) -> Self {
        let n = buf.len() * rg.len();
        if n == 0 {
            return RgOutputStats {
                mean: f64::NAN,
                std: f64::NAN,
                bound_share: f64::NAN,
                mean_bound_share: f64::NAN,
                mean_high_share: f64::NAN,
            };
        }
        let (mut sum, mut bound, mut mean_bound, mut high) = (0.0f64, 0usize, 0usize, 0usize);
        for row in 0..buf.len() {
            let base = row * buf.act_dim;
            for j in rg.clone() {
                let mu = buf.means[base + j];
                sum += mu as f64;
                bound += usize::from(output_at_bound(buf.actions[base + j]));
                let mu_at_bound = output_at_bound(mu);
                mean_bound += usize::from(mu_at_bound);
                high += usize::from(mu_at_bound && mu > 0.0);
            }
        }
        let std = buf.collect_std[rg.clone()]
            .iter()
            .map(|&s| s as f64)
            .sum::<f64>()
            / rg.len() as f64;
        RgOutputStats {
            mean: sum / n as f64,
            std,
            bound_share: bound as f64 / n as f64,
            mean_bound_share: mean_bound as f64 / n as f64,
            mean_high_share: high as f64 / n as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_samples_and_means_at_a_bound_in_the_rg_columns_only() {
        // 2 steps × 1 env, 3 action columns of which the first two are RG outputs.
        let mut buf = Rollout::new(2, 1, 1, 3);
        // Samples: 1.5 (clipped high), 0.0, | -2.0 (clipped low), 0.97 (within 2 %).
        buf.actions = vec![1.5, 0.0, 9.0, -2.0, 0.97, 9.0];
        // Means: 1.2 (beyond), 0.2, | 0.5, -0.5; the third column is not an RG output.
        buf.means = vec![1.2, 0.2, 9.0, 0.5, -0.5, 9.0];
        buf.collect_std = vec![0.5, 1.0, 7.0];
        let s = RgOutputStats::of(&buf, 0..2);
        assert!(
            (s.mean - (1.2 + 0.2 + 0.5 - 0.5) / 4.0).abs() < 1e-7,
            "{s:?}"
        );
        assert!((s.std - 0.75).abs() < 1e-7, "{s:?}");
        assert_eq!(s.bound_share, 0.75, "{s:?}");
        assert_eq!(s.mean_bound_share, 0.25, "{s:?}");
        assert_eq!(s.mean_high_share, 0.25, "{s:?}");
        let none = RgOutputStats::of(&buf, 0..0);
        assert!(none.mean.is_nan() && none.bound_share.is_nan());
    }
}
