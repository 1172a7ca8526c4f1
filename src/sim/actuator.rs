//! The joint actuator model (SPEC.md §2): explicit PD recomputed every physics step,
//! τ = Kp (q̂ − q) − Kd q̇, scaled by the motor strength, clamped to ±τ_max, with the torque
//! available in the direction of motion falling linearly to zero as |q̇| reaches q̇_max
//! (a DC motor's torque–speed line). Braking torque (against the motion) keeps the full limit.

/// Gains and limits of one actuator type (all 12 joints share it).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Actuator {
    pub kp: f32,
    pub kd: f32,
    pub torque_limit_nm: f32,
    pub speed_limit_rad_s: f32,
}

impl Actuator {
    /// Torque (N·m) for target `q_target`, position `q` and velocity `qd`; `strength` is the
    /// motor-strength scale (Table I: 0.8–1.2), applied to both the PD output and the limit.
    #[inline]
    pub fn torque(&self, q_target: f32, q: f32, qd: f32, strength: f32) -> f32 {
        let tau = strength * (self.kp * (q_target - q) - self.kd * qd);
        let limit = strength * self.torque_limit_nm;
        let (lo, hi) = if qd >= 0.0 {
            (-limit, limit * (1.0 - qd / self.speed_limit_rad_s).max(0.0))
        } else {
            (-limit * (1.0 + qd / self.speed_limit_rad_s).max(0.0), limit)
        };
        tau.clamp(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Actuator = Actuator {
        kp: 78.0,
        kd: 2.0,
        torque_limit_nm: 18.0,
        speed_limit_rad_s: 10.6,
    };

    #[test]
    fn pd_inside_limits() {
        // 78·0.1 − 2·0.5 = 6.8
        assert!((A.torque(0.1, 0.0, 0.5, 1.0) - 6.8).abs() < 1e-5);
        assert!((A.torque(0.1, 0.0, 0.5, 1.2) - 8.16).abs() < 1e-5);
    }

    #[test]
    fn clamps_and_speed_limit() {
        assert_eq!(A.torque(10.0, 0.0, 0.0, 1.0), 18.0);
        assert_eq!(A.torque(-10.0, 0.0, 0.0, 1.0), -18.0);
        // Moving at half the speed limit in +: only half the torque pushes further.
        assert!((A.torque(10.0, 0.0, 5.3, 1.0) - 9.0).abs() < 1e-4);
        // At or beyond the limit nothing pushes along the motion …
        assert_eq!(A.torque(10.0, 0.0, 10.6, 1.0), 0.0);
        assert_eq!(A.torque(10.0, 0.0, 20.0, 1.0), 0.0);
        // … but braking keeps the full limit.
        assert_eq!(A.torque(-10.0, 0.0, 20.0, 1.0), -18.0);
        assert_eq!(A.torque(10.0, 0.0, -20.0, 1.0), 18.0);
        assert_eq!(A.torque(-10.0, 0.0, -10.6, 1.0), 0.0);
    }
}
