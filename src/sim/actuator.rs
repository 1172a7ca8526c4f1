//! The joint actuator model (docs/spec.md §2): explicit PD recomputed every physics step,
//! τ = Kp (q̂ − q) − Kd q̇, scaled by the motor strength, clamped to ±τ_max, with the torque
//! available in the direction of motion limited by a DC motor's torque–speed curve: the full
//! τ_max up to the rated speed q̇_r, then a line to zero at the no-load speed q̇_0 (the
//! back-EMF of a voltage-limited motor, as Cheetah-Software's `ActuatorModel`). Braking
//! torque (against the motion) keeps the full limit. Limits and speeds are per joint role.

use crate::per_role::PerRole;

/// One joint's motor command: targets, gains and feed-forward torque.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotorGains {
    pub q_des: f32,
    pub qd_des: f32,
    pub kp: f32,
    pub kd: f32,
    pub tau_ff: f32,
}

/// Gains of all 12 joints and the limits of each joint role (ab/ad, hip, knee).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Actuator {
    pub kp: f32,
    pub kd: f32,
    /// Peak torque τ_max (N·m): at stall, up to the rated speed, and always when braking.
    pub torque_limit_nm: PerRole<f32>,
    /// No-load speed q̇_0 (rad/s): no torque pushes further along the motion beyond it.
    pub speed_limit_rad_s: PerRole<f32>,
    /// Rated speed q̇_r (rad/s) up to which τ_max is available along the motion; 0 (the
    /// default, and every policy file written before it existed) starts the line at stall.
    #[serde(default = "zero_speed", skip_serializing_if = "is_zero_speed")]
    pub rated_speed_rad_s: PerRole<f32>,
}

fn zero_speed() -> PerRole<f32> {
    PerRole::All(0.0)
}

fn is_zero_speed(v: &PerRole<f32>) -> bool {
    *v == zero_speed()
}

impl Actuator {
    /// The actuators `[sim]` describes.
    pub fn from_config(cfg: &super::config::SimConfig) -> Self {
        let f32s = |v: &PerRole<f64>| v.map(|x| x as f32);
        Actuator {
            kp: cfg.kp as f32,
            kd: cfg.kd as f32,
            torque_limit_nm: f32s(&cfg.torque_limit_nm),
            speed_limit_rad_s: f32s(&cfg.speed_limit_rad_s),
            rated_speed_rad_s: f32s(&cfg.rated_speed_rad_s),
        }
    }

    /// Torque (N·m) of a joint of role `role` for target `q_target`, position `q` and
    /// velocity `qd`; `strength` is the motor-strength scale (Table I: 0.8–1.2), applied to
    /// both the PD output and the limit.
    #[inline]
    pub fn torque(&self, role: usize, q_target: f32, q: f32, qd: f32, strength: f32) -> f32 {
        let tau = strength * (self.kp * (q_target - q) - self.kd * qd);
        self.limit(role, tau, qd, strength)
    }

    /// A motor driver's full command (as on the Mini Cheetah's motor controllers):
    /// τ = kp (q_des − q) + kd (q̇_des − q̇) + τ_ff, scaled and limited as [`Actuator::torque`].
    #[inline]
    pub fn torque_command(
        &self,
        role: usize,
        c: &MotorGains,
        q: f32,
        qd: f32,
        strength: f32,
    ) -> f32 {
        let tau = strength * (c.kp * (c.q_des - q) + c.kd * (c.qd_des - qd) + c.tau_ff);
        self.limit(role, tau, qd, strength)
    }

    /// The share of τ_max available along the motion at joint speed |q̇| = `speed`:
    /// 1 − max(|q̇| − q̇_r, 0) / (q̇_0 − q̇_r), at least 0.
    #[inline]
    pub fn speed_factor(&self, role: usize, speed: f32) -> f32 {
        let rated = self.rated_speed_rad_s.role(role);
        let no_load = self.speed_limit_rad_s.role(role);
        (1.0 - (speed - rated).max(0.0) / (no_load - rated)).max(0.0)
    }

    /// Clamps to ±τ_max with the torque–speed curve in the direction of motion.
    #[inline]
    fn limit(&self, role: usize, tau: f32, qd: f32, strength: f32) -> f32 {
        let limit = strength * self.torque_limit_nm.role(role);
        let along = limit * self.speed_factor(role, qd.abs());
        let (lo, hi) = if qd >= 0.0 {
            (-limit, along)
        } else {
            (-along, limit)
        };
        tau.clamp(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Today's default: 18 N·m, the line from stall to zero at 10.6 rad/s.
    const A: Actuator = Actuator {
        kp: 78.0,
        kd: 2.0,
        torque_limit_nm: PerRole::All(18.0),
        speed_limit_rad_s: PerRole::All(10.6),
        rated_speed_rad_s: PerRole::All(0.0),
    };

    #[test]
    fn pd_inside_limits() {
        // 78·0.1 − 2·0.5 = 6.8
        assert!((A.torque(0, 0.1, 0.0, 0.5, 1.0) - 6.8).abs() < 1e-5);
        assert!((A.torque(1, 0.1, 0.0, 0.5, 1.2) - 8.16).abs() < 1e-5);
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
            A.torque_command(2, &c, 0.0, 0.5, 1.1),
            A.torque(2, 0.1, 0.0, 0.5, 1.1)
        );
        // Damping only (safe mode): −kd (q̇ − 0).
        let damp = MotorGains {
            kp: 0.0,
            kd: 1.0,
            ..c
        };
        assert!((A.torque_command(0, &damp, 0.3, 2.0, 1.0) + 2.0).abs() < 1e-6);
        let ff = MotorGains {
            tau_ff: 1.5,
            qd_des: 1.0,
            ..c
        };
        // 78·0.1 + 2·(1 − 0.5) + 1.5 = 10.3
        assert!((A.torque_command(0, &ff, 0.0, 0.5, 1.0) - 10.3).abs() < 1e-5);
    }

    #[test]
    fn clamps_and_speed_limit() {
        assert_eq!(A.torque(0, 10.0, 0.0, 0.0, 1.0), 18.0);
        assert_eq!(A.torque(0, -10.0, 0.0, 0.0, 1.0), -18.0);
        // Moving at half the speed limit in +: only half the torque pushes further.
        assert!((A.torque(0, 10.0, 0.0, 5.3, 1.0) - 9.0).abs() < 1e-4);
        // At or beyond the limit nothing pushes along the motion …
        assert_eq!(A.torque(0, 10.0, 0.0, 10.6, 1.0), 0.0);
        assert_eq!(A.torque(0, 10.0, 0.0, 20.0, 1.0), 0.0);
        // … but braking keeps the full limit.
        assert_eq!(A.torque(0, -10.0, 0.0, 20.0, 1.0), -18.0);
        assert_eq!(A.torque(0, 10.0, 0.0, -20.0, 1.0), 18.0);
        assert_eq!(A.torque(0, -10.0, 0.0, -10.6, 1.0), 0.0);
    }

    /// Cheetah-Software's `ActuatorModel::getTorque` (ActuatorModel.h) for a command τ_des
    /// at joint speed q̇, friction off: the motor current the voltage allows, then the clamp.
    fn cheetah_software_torque(tau_des: f64, qd: f64, gear: f64) -> f64 {
        let (kt, r_ohm, v_bus, tau_motor_max) = (0.05, 0.173, 24.0, 3.0);
        let i_des = tau_des / gear / (kt * 1.5);
        let bemf = qd * gear * kt * 2.0;
        let v = (i_des * r_ohm + bemf).clamp(-v_bus, v_bus);
        gear * (1.5 * kt * (v - bemf) / r_ohm).clamp(-tau_motor_max, tau_motor_max)
    }

    #[test]
    fn a_rated_speed_and_a_no_load_speed_reproduce_the_cheetah_software_motor() {
        // The same motor constants as `cheetah_software_torque`, per role: N 6, 6, 9.33.
        let gears = [6.0, 6.0, 9.33];
        let (kt, r_ohm, v_bus, tau_motor_max) = (0.05f64, 0.173, 24.0, 3.0);
        let no_load = gears.map(|n| v_bus / (2.0 * kt * n));
        let peak = gears.map(|n| tau_motor_max * n);
        // τ_hi(q̇) = (1.5 kt N / R)(V − 2 kt N q̇) reaches the peak at the rated speed.
        let rated: [f64; 3] = std::array::from_fn(|r| {
            (v_bus - peak[r] * r_ohm / (1.5 * kt * gears[r])) / (2.0 * kt * gears[r])
        });
        // Cheetah-Software's own test asserts 18 N·m, 28.47 and 40 rad/s for the hip.
        assert!((peak[1] - 18.0).abs() < 1e-9);
        assert!((rated[1] - 28.47).abs() < 0.01 && (no_load[1] - 40.0).abs() < 1e-9);
        let m = Actuator {
            kp: 0.0,
            kd: 0.0,
            torque_limit_nm: PerRole::Roles(peak.map(|v| v as f32)),
            speed_limit_rad_s: PerRole::Roles(no_load.map(|v| v as f32)),
            rated_speed_rad_s: PerRole::Roles(rated.map(|v| v as f32)),
        };
        for role in 0..3 {
            for k in 0..=50 {
                let qd = -50.0 + 2.0 * k as f64;
                // Below no-load speed the two agree for any command; beyond it
                // Cheetah-Software forces braking and rhyloc gives no torque along the motion.
                if qd.abs() >= no_load[role] {
                    continue;
                }
                for tau_des in [-100.0, -10.0, 0.0, 5.0, 100.0] {
                    let ff = MotorGains {
                        tau_ff: tau_des as f32,
                        ..Default::default()
                    };
                    let ours = m.torque_command(role, &ff, 0.0, qd as f32, 1.0) as f64;
                    let theirs = cheetah_software_torque(tau_des, qd, gears[role]);
                    assert!(
                        (ours - theirs).abs() < 1e-3,
                        "role {role} q̇ {qd} τ_des {tau_des}: {ours} vs {theirs}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_rated_speed_curve_at_stall_rated_no_load_and_braking() {
        let m = Actuator {
            rated_speed_rad_s: PerRole::Roles([28.5, 28.5, 18.3]),
            speed_limit_rad_s: PerRole::Roles([40.0, 40.0, 25.7]),
            torque_limit_nm: PerRole::Roles([18.0, 18.0, 28.0]),
            ..A
        };
        let push = |role, qd| m.torque(role, 100.0, 0.0, qd, 1.0);
        // Stall and up to the rated speed: the full peak, per role.
        assert_eq!(push(1, 0.0), 18.0);
        assert_eq!(push(2, 0.0), 28.0);
        assert_eq!(push(1, 28.5), 18.0);
        assert_eq!(push(2, 18.3), 28.0);
        // Half-way from rated to no-load: half the peak (hip 34.25 rad/s, knee 22.0).
        assert!((push(1, 34.25) - 9.0).abs() < 1e-4);
        assert!((push(2, 22.0) - 14.0).abs() < 1e-3);
        // At and beyond no-load: nothing along the motion.
        assert_eq!(push(1, 40.0), 0.0);
        assert_eq!(push(2, 30.0), 0.0);
        assert_eq!(m.torque(2, -100.0, 0.0, -30.0, 1.0), 0.0);
        // Braking keeps the peak at any speed, and the motor strength scales it.
        assert_eq!(m.torque(1, -100.0, 0.0, 50.0, 1.0), -18.0);
        assert_eq!(m.torque(2, 100.0, 0.0, -50.0, 1.0), 28.0);
        assert!((m.torque(2, 100.0, 0.0, -50.0, 0.8) - 22.4).abs() < 1e-5);
        // The ab/ad role reads the ab/ad values, in both directions of motion.
        assert!((m.torque(0, -100.0, 0.0, -34.25, 1.0) + 9.0).abs() < 1e-4);
        assert!((m.torque(0, 100.0, 0.0, 34.25, 1.0) - 9.0).abs() < 1e-4);
    }
}
