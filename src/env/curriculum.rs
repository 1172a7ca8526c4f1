//! The curriculum factor k_c on reward terms 4–15 (paper Sec. III-F):
//! k_c ← k_c^{k_d} once per training iteration, from k_c0 towards 1 — optionally only after
//! iterations in which the robot tracked its forward command well enough.

use serde::{Deserialize, Serialize};

use crate::config::CurriculumConfig;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curriculum {
    pub k_c: f64,
    pub k_d: f64,
    /// Share of term 1's weight its reward per step must reach for k_c to advance (0: always).
    #[serde(default)]
    pub tracking_gate: f64,
}

impl Curriculum {
    pub fn new(cfg: &CurriculumConfig) -> Self {
        Curriculum {
            k_c: cfg.k_c0,
            k_d: cfg.k_d,
            tracking_gate: cfg.tracking_gate,
        }
    }

    /// One iteration's update.
    pub fn advance(&mut self) {
        self.k_c = self.k_c.powf(self.k_d);
    }

    /// One iteration's update under the gate: advances if the iteration's forward-velocity
    /// reward per step was at least `tracking_gate` of the term's weight
    /// (`tracking_share` = reward per step / weight); otherwise steps back,
    /// k_c ← k_c^{1/k_d}, but not below `k_c0`, so that gait terms which outgrew walking
    /// shrink until walking pays again (a curriculum that levels down as well as up).
    pub fn advance_gated(&mut self, tracking_share: f64, k_c0: f64) {
        if self.tracking_gate <= 0.0 || tracking_share >= self.tracking_gate {
            self.advance();
        } else {
            self.k_c = self.k_c.powf(1.0 / self.k_d).max(k_c0.min(self.k_c));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rises_to_one_as_the_paper_says() {
        let cfg = CurriculumConfig {
            k_c0: 0.2,
            k_d: 0.99,
            ..CurriculumConfig::default()
        };
        let mut c = Curriculum::new(&cfg);
        assert_eq!(c.k_c, 0.2);
        c.advance();
        assert!((c.k_c - 0.2f64.powf(0.99)).abs() < 1e-15);
        for _ in 0..999 {
            c.advance();
        }
        // After 1000 iterations k_c ← k_c^k_d gives 0.2^(0.99^1000) ≈ 0.99993.
        assert!((c.k_c - 0.2f64.powf(0.99f64.powi(1000))).abs() < 1e-9);
        assert!(c.k_c > 0.999 && c.k_c < 1.0);
    }

    #[test]
    fn a_gated_curriculum_waits_for_tracking_and_steps_back_without_it() {
        let cfg = CurriculumConfig {
            k_c0: 0.1,
            k_d: 0.99,
            tracking_gate: 0.6,
            ..CurriculumConfig::default()
        };
        let mut c = Curriculum::new(&cfg);
        c.advance_gated(0.59, 0.1);
        assert_eq!(c.k_c, 0.1, "never below k_c0");
        c.advance_gated(0.6, 0.1);
        c.advance_gated(0.7, 0.1);
        let up = 0.1f64.powf(0.99 * 0.99);
        assert!((c.k_c - up).abs() < 1e-15);
        c.advance_gated(f64::NAN, 0.1);
        assert!(
            (c.k_c - 0.1f64.powf(0.99)).abs() < 1e-12,
            "no reward measured: back"
        );
        let mut open = Curriculum::new(&CurriculumConfig::default());
        open.advance_gated(0.0, 0.3);
        assert_eq!(open.k_c, 0.3f64.powf(0.997), "gate 0 is the paper's rule");
    }
}
