//! The deploy loop's checks on what the driver reports, after Cheetah-Software's safety
//! checker: stale or missing frames, lost IMU samples, stuck encoders, non-finite values and
//! joints beyond their limits. Each period's read goes through [`Safety::check`], which
//! keeps the last good frame and IMU sample and says when the loop must stop acting.

use super::driver::{DriverFault, ImuSample, SensorFrame};
use crate::robot::NUM_JOINTS;
use crate::runtime::spec::joint_names;

/// A frame older than this (s) is stale (nominal latency is 16–28 ms).
pub const STALE_AFTER_S: f64 = 0.05;
/// Control periods the loop may run on a held (last good) frame before it gives up.
pub const MAX_HELD_PERIODS: u32 = 3;
/// Control periods the loop may run on a held IMU sample before it gives up.
pub const MAX_HELD_IMU_PERIODS: u32 = 5;
/// Identical encoder readings in a row that mean the encoder is stuck (noise never repeats).
pub const STUCK_ENCODER_PERIODS: u32 = 10;
/// How far beyond its limits (rad) a joint may read before the loop stops.
pub const JOINT_LIMIT_MARGIN_RAD: f32 = 0.2;

/// Something worth logging that is not (yet) a fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Notice {
    /// No usable frame this period; the age of the newest one (ms), if any arrived.
    StaleOrMissingFrame {
        age_ms: Option<f64>,
    },
    ImuDropped,
}

/// The checker's state.
#[derive(Clone, Debug)]
pub struct Safety {
    q_lower: [f32; NUM_JOINTS],
    q_upper: [f32; NUM_JOINTS],
    last_frame: Option<SensorFrame>,
    last_imu: Option<ImuSample>,
    held: u32,
    held_imu: u32,
    same_q: [u32; NUM_JOINTS],
    pub imu_frames_dropped: u32,
    pub frames_missing_or_stale: u32,
}

impl Safety {
    /// A checker for a robot with these joint limits (rad).
    pub fn new(q_lower: [f32; NUM_JOINTS], q_upper: [f32; NUM_JOINTS]) -> Self {
        Safety {
            q_lower,
            q_upper,
            last_frame: None,
            last_imu: None,
            held: 0,
            held_imu: 0,
            same_q: [0; NUM_JOINTS],
            imu_frames_dropped: 0,
            frames_missing_or_stale: 0,
        }
    }

    /// A fresh checker for a re-armed loop, keeping this one's counts.
    pub fn rearmed(&self) -> Self {
        Safety {
            imu_frames_dropped: self.imu_frames_dropped,
            frames_missing_or_stale: self.frames_missing_or_stale,
            ..Safety::new(self.q_lower, self.q_upper)
        }
    }

    /// The last good frame and IMU sample, once both exist.
    pub fn latest(&self) -> Option<(SensorFrame, ImuSample)> {
        Some((self.last_frame?, self.last_imu?))
    }

    /// Takes this period's read at driver time `t_s`; pushes what is worth logging to
    /// `notices` and returns why the loop must stop acting, if it must.
    pub fn check(
        &mut self,
        t_s: f64,
        read: Result<Option<SensorFrame>, DriverFault>,
        notices: &mut Vec<Notice>,
    ) -> Option<String> {
        let frame = match read {
            Err(e) => return Some(format!("driver: {}", e.0)),
            Ok(Some(f)) if t_s - f.stamp_s <= STALE_AFTER_S => f,
            Ok(other) => {
                self.frames_missing_or_stale += 1;
                notices.push(Notice::StaleOrMissingFrame {
                    age_ms: other.map(|f| (t_s - f.stamp_s) * 1e3),
                });
                self.held += 1;
                return (self.held > MAX_HELD_PERIODS).then(|| match other {
                    Some(f) => format!(
                        "sensor frames stale: newest is {:.0} ms old (limit {:.0} ms) for {} periods",
                        (t_s - f.stamp_s) * 1e3,
                        STALE_AFTER_S * 1e3,
                        self.held
                    ),
                    None => format!("no sensor frame for {} periods", self.held),
                });
            }
        };
        self.held = 0;
        let mut fault = self.stuck_encoder(&frame);
        if fault.is_none() {
            fault = self.bad_values(&frame);
        }
        match frame.imu {
            Some(i) => {
                self.last_imu = Some(i);
                self.held_imu = 0;
            }
            None => {
                self.imu_frames_dropped += 1;
                notices.push(Notice::ImuDropped);
                self.held_imu += 1;
                if self.held_imu > MAX_HELD_IMU_PERIODS && fault.is_none() {
                    fault = Some(format!("IMU lost for {} periods", self.held_imu));
                }
            }
        }
        self.last_frame = Some(frame);
        fault
    }

    /// An encoder whose reading has not changed for [`STUCK_ENCODER_PERIODS`].
    fn stuck_encoder(&mut self, f: &SensorFrame) -> Option<String> {
        let prev = self.last_frame.as_ref()?;
        let mut fault = None;
        for (j, same) in self.same_q.iter_mut().enumerate() {
            *same = if f.q_rad[j] == prev.q_rad[j] {
                *same + 1
            } else {
                0
            };
            if *same >= STUCK_ENCODER_PERIODS && fault.is_none() {
                fault = Some(format!(
                    "encoder {} stuck at {:.3} rad for {} periods",
                    joint_names()[j],
                    f.q_rad[j],
                    *same
                ));
            }
        }
        fault
    }

    /// Non-finite values, or a joint beyond its limits by more than the margin.
    fn bad_values(&self, f: &SensorFrame) -> Option<String> {
        let imu_ok = f.imu.is_none_or(|i| {
            i.quat_wxyz
                .iter()
                .chain(&i.gyro_rad_s)
                .chain(&i.accel_m_s2)
                .all(|v| v.is_finite())
        });
        if !f.q_rad.iter().chain(&f.qd_rad_s).all(|v| v.is_finite()) || !imu_ok {
            return Some("non-finite sensor value".into());
        }
        let (lo, hi) = (&self.q_lower, &self.q_upper);
        (0..NUM_JOINTS).find_map(|j| {
            let q = f.q_rad[j];
            (q < lo[j] - JOINT_LIMIT_MARGIN_RAD || q > hi[j] + JOINT_LIMIT_MARGIN_RAD).then(|| {
                format!(
                    "joint {} reads {q:.3} rad, beyond its limits [{:.2}, {:.2}]",
                    joint_names()[j],
                    lo[j],
                    hi[j]
                )
            })
        })
    }
}
