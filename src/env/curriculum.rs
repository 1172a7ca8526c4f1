//! The curriculum factor k_c on reward terms 4–15 (paper Sec. III-F):
//! k_c ← k_c^{k_d} once per training iteration, from k_c0 towards 1.

use serde::{Deserialize, Serialize};

use crate::config::CurriculumConfig;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curriculum {
    pub k_c: f64,
    pub k_d: f64,
}

impl Curriculum {
    pub fn new(cfg: &CurriculumConfig) -> Self {
        Curriculum {
            k_c: cfg.k_c0,
            k_d: cfg.k_d,
        }
    }

    /// One iteration's update.
    pub fn advance(&mut self) {
        self.k_c = self.k_c.powf(self.k_d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rises_to_one_as_the_paper_says() {
        let mut c = Curriculum::new(&CurriculumConfig::default());
        assert_eq!(c.k_c, 0.3);
        c.advance();
        assert!((c.k_c - 0.3f64.powf(0.997)).abs() < 1e-15);
        for _ in 0..2999 {
            c.advance();
        }
        // After 3000 iterations: 0.3^(0.997^3000) ≈ 0.99985.
        assert!((c.k_c - 0.3f64.powf(0.997f64.powi(3000))).abs() < 1e-9);
        assert!(c.k_c > 0.999 && c.k_c < 1.0);
    }
}
