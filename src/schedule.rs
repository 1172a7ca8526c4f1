//! What changes over a training run, declared in a config's `[schedule]` table: the
//! curriculum factor k_c, the entropy coefficient, the learning rate, the mirror-loss
//! weight, any reward weight and the task (command ranges, push force, observation
//! noise), each a piecewise-linear curve over env steps (or iterations). One config then
//! holds a whole recipe instead of a chain of `--init` runs.
//!
//! ```toml
//! [schedule]
//! over = "env_steps"                            # or "iterations"
//! k_c = [[0, 0.1], [3e6, 0.3], [9e6, 1.0]]      # replaces k_c ← k_c^k_d
//! entropy_coef = [[0, 0.004], [4e6, 0.002]]
//! [schedule.reward_weights]
//! foot_slip = [[0, -0.07], [2e6, -0.4]]
//! ```
//!
//! A curve is its value at the points, linear in between, its first value before the first
//! point and its last after the last.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// What a curve's first coordinates count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// Environment steps collected before the iteration (all environments together).
    #[default]
    EnvSteps,
    /// Iterations completed before the iteration.
    Iterations,
}

/// Points (x, value) with x strictly increasing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Curve(pub Vec<[f64; 2]>);

impl Curve {
    /// The value at `x`: linear between points, constant outside them.
    pub fn at(&self, x: f64) -> f64 {
        let p = &self.0;
        let Some(first) = p.first() else {
            return f64::NAN;
        };
        if x <= first[0] {
            return first[1];
        }
        for w in p.windows(2) {
            let ([x0, y0], [x1, y1]) = (w[0], w[1]);
            if x <= x1 {
                return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
            }
        }
        p[p.len() - 1][1]
    }

    /// Why the points cannot be used, if they cannot: none, a non-finite or negative x, x not
    /// strictly increasing, or a value outside `lo..=hi`.
    pub fn problem(&self, lo: f64, hi: f64) -> Option<String> {
        if self.0.is_empty() {
            return Some("needs at least one [x, value] point".into());
        }
        for (k, [x, y]) in self.0.iter().enumerate() {
            if !x.is_finite() || *x < 0.0 {
                return Some(format!("point {k}: x = {x} must be finite and ≥ 0"));
            }
            if !y.is_finite() || *y < lo || *y > hi {
                return Some(format!("point {k}: value {y} is outside {lo} ..= {hi}"));
            }
            if k > 0 && *x <= self.0[k - 1][0] {
                return Some(format!(
                    "point {k}: x = {x} must exceed the previous point's {}",
                    self.0[k - 1][0]
                ));
            }
        }
        None
    }
}

/// The `[schedule]` table; every curve is optional and an absent one leaves its setting
/// at the config's constant value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Schedule {
    pub over: Axis,
    /// Start the clock once the robot walks: it stays at 0 (every curve at its first value)
    /// until the first iteration whose forward-velocity reward (term 1) per step reaches
    /// this share of the term's weight, and counts from that iteration on (0: from the
    /// first step). Performance-gated, as legged_gym's curricula level up: a run that finds
    /// walking late gets the harder task, the lower entropy and the later weights late too.
    #[serde(skip_serializing_if = "is_zero")]
    pub start_share: f64,
    /// The curriculum factor on reward terms 4–15; replaces the rule k_c ← k_c^k_d.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_c: Option<Curve>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub entropy_coef: Option<Curve>,
    /// Needs `ppo.desired_kl = 0` (a fixed, not an adaptive, rate).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub learning_rate: Option<Curve>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mirror_loss_coef: Option<Curve>,
    /// The bound on every action σ (`ppo.action_std_max`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub action_std_max: Option<Curve>,
    /// Reward weights by term name ([`crate::reward::TERMS`]).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub reward_weights: BTreeMap<String, Curve>,
    /// A task curriculum (legged_gym's command and push curricula): the upper end of
    /// v̂x's range (m/s; the lower end stays `env.command.vx[0]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command_vx_max: Option<Curve>,
    /// v̂y's range as [−v, v] (m/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command_vy: Option<Curve>,
    /// ω̂z's range as [−w, w] (rad/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command_wz: Option<Curve>,
    /// Pushes' force as a share of `env.push.force_n` (0: pushes of 0 N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub push_scale: Option<Curve>,
    /// Sustained pulls' force as a share of `env.drag.force_n`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drag_scale: Option<Curve>,
    /// Observation noise as a share of `env.noise`'s amplitudes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_scale: Option<Curve>,
}

impl Schedule {
    /// No curve at all (the table is then left out of written configs).
    pub fn is_empty(&self) -> bool {
        self.k_c.is_none()
            && self.entropy_coef.is_none()
            && self.learning_rate.is_none()
            && self.mirror_loss_coef.is_none()
            && self.action_std_max.is_none()
            && self.reward_weights.is_empty()
            && self.command_vx_max.is_none()
            && self.command_vy.is_none()
            && self.command_wz.is_none()
            && self.push_scale.is_none()
            && self.drag_scale.is_none()
            && self.noise_scale.is_none()
    }

    /// The schedule's clock after `iterations` and `env_steps`: the axis value, or with
    /// `start_share` the axis value since `started` (the axis value of the iteration that
    /// met it; 0 until then).
    pub fn clock(&self, iterations: usize, env_steps: u64, started: Option<f64>) -> f64 {
        let x = self.progress(iterations, env_steps);
        if self.start_share <= 0.0 {
            return x;
        }
        started.map_or(0.0, |s| (x - s).max(0.0))
    }

    /// Where a run stands on this schedule's axis after `iterations` iterations and
    /// `env_steps` environment steps.
    pub fn progress(&self, iterations: usize, env_steps: u64) -> f64 {
        match self.over {
            Axis::EnvSteps => env_steps as f64,
            Axis::Iterations => iterations as f64,
        }
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gated_clock_holds_at_zero_then_counts_from_the_start() {
        let mut s = Schedule::default();
        assert_eq!(s.clock(3, 5000, None), 5000.0, "ungated: the axis itself");
        s.start_share = 0.5;
        assert_eq!(s.clock(3, 5000, None), 0.0, "gated, not yet met");
        assert_eq!(s.clock(3, 5000, Some(4000.0)), 1000.0);
        s.over = Axis::Iterations;
        assert_eq!(s.clock(7, 5000, Some(2.0)), 5.0);
    }

    #[test]
    fn a_curve_interpolates_and_holds_its_ends() {
        let c = Curve(vec![[10.0, 1.0], [20.0, 3.0], [40.0, -1.0]]);
        assert_eq!(c.at(0.0), 1.0);
        assert_eq!(c.at(10.0), 1.0);
        assert_eq!(c.at(15.0), 2.0);
        assert_eq!(c.at(20.0), 3.0);
        assert_eq!(c.at(30.0), 1.0);
        assert_eq!(c.at(40.0), -1.0);
        assert_eq!(c.at(1e9), -1.0);
        assert_eq!(Curve(vec![[0.0, 0.5]]).at(7.0), 0.5);
    }

    #[test]
    fn bad_points_are_named() {
        let p = |v: Vec<[f64; 2]>| Curve(v).problem(0.0, 1.0).unwrap_or_default();
        assert!(p(vec![]).contains("at least one"));
        assert!(p(vec![[0.0, 0.1], [0.0, 0.2]]).starts_with("point 1: x = 0"));
        assert!(p(vec![[-1.0, 0.1]]).contains("≥ 0"));
        assert!(p(vec![[0.0, 2.0]]).contains("outside 0 ..= 1"));
        assert!(
            Curve(vec![[0.0, 0.1], [5.0, 1.0]])
                .problem(0.0, 1.0)
                .is_none()
        );
    }
}
