//! What the robot's own sensors see (IMU and encoders), recorded every physics step so that
//! a latency of 16–28 ms (docs/spec.md §4, Table I) is a delay line at the physics rate.

use rapier3d::math::Vector;

use crate::robot::NUM_JOINTS;

/// One proprioceptive sample, all in the trunk (IMU) frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorFrame {
    pub base_lin_vel_body: Vector,
    pub base_ang_vel_body: Vector,
    /// Unit gravity direction; (0, 0, −1) when level.
    pub gravity_body: Vector,
    pub q_rad: [f32; NUM_JOINTS],
    pub qd_rad_s: [f32; NUM_JOINTS],
}

/// A ring buffer of the last `capacity` frames.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SensorHistory {
    frames: Vec<SensorFrame>,
    /// Index of the newest frame.
    head: usize,
}

impl SensorHistory {
    pub fn new(capacity: usize) -> Self {
        SensorHistory {
            frames: vec![SensorFrame::default(); capacity.max(1)],
            head: 0,
        }
    }

    /// Fills the whole history with `f` (after a reset nothing older exists).
    pub fn fill(&mut self, f: SensorFrame) {
        self.frames.iter_mut().for_each(|x| *x = f);
    }

    pub fn push(&mut self, f: SensorFrame) {
        self.head = (self.head + 1) % self.frames.len();
        self.frames[self.head] = f;
    }

    /// The frame recorded `age` pushes before the newest (0 = newest), clamped to the
    /// oldest one kept.
    pub fn delayed(&self, age: usize) -> &SensorFrame {
        let n = self.frames.len();
        let age = age.min(n - 1);
        &self.frames[(self.head + n - age) % n]
    }

    pub fn capacity(&self) -> usize {
        self.frames.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(v: f32) -> SensorFrame {
        SensorFrame {
            base_lin_vel_body: Vector::splat(v),
            ..Default::default()
        }
    }

    #[test]
    fn delay_line_returns_the_sample_of_that_age() {
        let mut h = SensorHistory::new(4);
        h.fill(frame(-1.0));
        assert_eq!(h.delayed(3).base_lin_vel_body.x, -1.0);
        for k in 0..10 {
            h.push(frame(k as f32));
        }
        assert_eq!(h.delayed(0).base_lin_vel_body.x, 9.0);
        assert_eq!(h.delayed(2).base_lin_vel_body.x, 7.0);
        assert_eq!(h.delayed(3).base_lin_vel_body.x, 6.0);
        // Older than kept: the oldest.
        assert_eq!(h.delayed(100).base_lin_vel_body.x, 6.0);
    }
}
