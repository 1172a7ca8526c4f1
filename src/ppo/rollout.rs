//! Rollout storage and generalised advantage estimation with time-out bootstrapping.

/// T steps × N environments of experience, row-major by step then environment.
#[derive(Clone, Debug, Default)]
pub struct Rollout {
    pub steps: usize,
    pub envs: usize,
    pub obs_dim: usize,
    pub act_dim: usize,
    /// Normalised observations as the networks saw them.
    pub obs: Vec<f32>,
    /// The same observations before normalisation (what the mirror loss mirrors).
    pub obs_raw: Vec<f32>,
    pub actions: Vec<f32>,
    pub means: Vec<f32>,
    /// The action columns that are RG outputs (empty without an RG): what the RG bounds
    /// loss acts on.
    pub rg_outputs: std::ops::Range<usize>,
    /// The policy's σ while this rollout was collected (state-independent).
    pub collect_std: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
    pub rewards: Vec<f32>,
    /// The episode ended after this step (termination or time-out).
    pub dones: Vec<bool>,
    pub timeouts: Vec<bool>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

impl Rollout {
    pub fn new(steps: usize, envs: usize, obs_dim: usize, act_dim: usize) -> Self {
        let n = steps * envs;
        Rollout {
            steps,
            envs,
            obs_dim,
            act_dim,
            obs: vec![0.0; n * obs_dim],
            obs_raw: vec![0.0; n * obs_dim],
            actions: vec![0.0; n * act_dim],
            means: vec![0.0; n * act_dim],
            rg_outputs: 0..0,
            collect_std: vec![1.0; act_dim],
            log_probs: vec![0.0; n],
            values: vec![0.0; n],
            rewards: vec![0.0; n],
            dones: vec![false; n],
            timeouts: vec![false; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
        }
    }

    pub fn len(&self) -> usize {
        self.steps * self.envs
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// GAE(γ, λ). A time-out is not a real end: its reward gets γ·V(s_t) added (the value of
    /// the state it was cut off in, as rsl_rl does), then the trace is cut like any end.
    /// `last_values` are V of the observations after the last step.
    pub fn compute_gae(&mut self, last_values: &[f32], gamma: f32, lambda: f32) {
        let (t_n, n) = (self.steps, self.envs);
        for i in 0..t_n * n {
            if self.timeouts[i] {
                self.rewards[i] += gamma * self.values[i];
            }
        }
        let mut gae = vec![0.0f32; n];
        for t in (0..t_n).rev() {
            for e in 0..n {
                let i = t * n + e;
                let next_value = if t + 1 == t_n {
                    last_values[e]
                } else {
                    self.values[i + n]
                };
                let not_done = if self.dones[i] { 0.0 } else { 1.0 };
                let delta = self.rewards[i] + gamma * next_value * not_done - self.values[i];
                gae[e] = delta + gamma * lambda * not_done * gae[e];
                self.advantages[i] = gae[e];
                self.returns[i] = gae[e] + self.values[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_by_hand() {
        // One env, three steps, done after step 1 (index 1), γ = 0.5, λ = 0.5.
        let mut r = Rollout::new(3, 1, 1, 1);
        r.rewards = vec![1.0, 2.0, 3.0];
        r.values = vec![0.5, 1.0, 2.0];
        r.dones = vec![false, true, false];
        r.compute_gae(&[4.0], 0.5, 0.5);
        // t2: δ = 3 + 0.5·4 − 2 = 3 → A = 3
        // t1: δ = 2 − 1 = 1 (done) → A = 1
        // t0: δ = 1 + 0.5·1 − 0.5 = 1 → A = 1 + 0.25·1 = 1.25
        assert_eq!(r.advantages, vec![1.25, 1.0, 3.0]);
        assert_eq!(r.returns, vec![1.75, 2.0, 5.0]);
    }

    #[test]
    fn timeouts_bootstrap_from_the_value() {
        let mut r = Rollout::new(1, 2, 1, 1);
        r.rewards = vec![1.0, 1.0];
        r.values = vec![10.0, 10.0];
        r.dones = vec![true, true];
        r.timeouts = vec![true, false];
        r.compute_gae(&[0.0, 0.0], 0.9, 0.95);
        // Time-out: 1 + 0.9·10 − 10 = 0; termination: 1 − 10 = −9.
        assert!((r.advantages[0] - 0.0).abs() < 1e-6);
        assert!((r.advantages[1] + 9.0).abs() < 1e-6);
    }
}
