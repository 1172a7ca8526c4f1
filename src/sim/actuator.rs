//! The joint actuator model (docs/spec.md §2): explicit PD recomputed every physics step,
//! τ = Kp (q̂ − q) − Kd q̇, scaled by the motor strength, clamped to ±τ_max, with the torque
//! available in the direction of motion falling linearly to zero as |q̇| reaches q̇_max
//! (a DC motor's torque–speed line). Braking torque (against the motion) keeps the full limit.

/// One joint's motor command: targets, gains and feed-forward torque.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotorGains {
    pub q_des: f32,
    pub qd_des: f32,
    pub kp: f32,
    pub kd: f32,
    pub tau_ff: f32,
}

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
        self.limit(tau, qd, strength)
    }

    /// A motor driver's full command (as on the Mini Cheetah's motor controllers):
    /// τ = kp (q_des − q) + kd (q̇_des − q̇) + τ_ff, scaled and limited as [`Actuator::torque`].
    #[inline]
    pub fn torque_command(&self, c: &MotorGains, q: f32, qd: f32, strength: f32) -> f32 {
        let tau = strength * (c.kp * (c.q_des - q) + c.kd * (c.qd_des - qd) + c.tau_ff);
        self.limit(tau, qd, strength)
    }

    /// Clamps to ±τ_max with the torque–speed line in the direction of motion.
    #[inline]
    fn limit(&self, tau: f32, qd: f32, strength: f32) -> f32 {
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
    fn a_full_command_equals_the_pd_at_the_same_gains_and_adds_feed_forward() {
        let c = MotorGains {
            q_des: 0.1,
            qd_des: 0.0,
            kp: 78.0,
            kd: 2.0,
            tau_ff: 0.0,
        };
        assert_eq!(
            A.torque_command(&c, 0.0, 0.5, 1.1),
            A.torque(0.1, 0.0, 0.5, 1.1)
        );
        // Damping only (safe mode): −kd (q̇ − 0).
        let damp = MotorGains {
            kp: 0.0,
            kd: 1.0,
            ..c
        };
        assert!((A.torque_command(&damp, 0.3, 2.0, 1.0) + 2.0).abs() < 1e-6);
        let ff = MotorGains {
            tau_ff: 1.5,
            qd_des: 1.0,
            ..c
        };
        // 78·0.1 + 2·(1 − 0.5) + 1.5 = 10.3
        assert!((A.torque_command(&ff, 0.0, 0.5, 1.0) - 10.3).abs() < 1e-5);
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
