//! The deploy log: an MCAP file written with the Foxglove SDK ([`crate::viz::recorder`]).
//! The robot itself in Foxglove's schemas — every link's frame, its geometry, the feet by
//! contact, the ground, the velocity arrows ([`crate::viz::TOPICS`]) — and the loop's own
//! messages as JSON on the [`TOPICS`] below. [`write_period`] writes one control period;
//! `/policy` holds the observation and the action, so a log can be replayed against an
//! exported policy.

use std::path::PathBuf;

use super::period::Period;
use super::safety::Notice;
use crate::error::Error;
use crate::robot::RobotModel;
use crate::sim::Terrain;
use crate::viz::recorder::{JsonTopic, Recorder, Sinks};
use crate::viz::{Estimated, RobotView};

/// The loop's own topics (JSON), with their schema titles.
pub const TOPICS: [JsonTopic; 10] = [
    ("/joint_states", "rhyloc.JointStates"),
    ("/imu", "rhyloc.Imu"),
    ("/velocity", "rhyloc.Velocity"),
    ("/rhythm", "rhyloc.Rhythm"),
    ("/contacts", "rhyloc.Contacts"),
    ("/command", "rhyloc.Command"),
    ("/motor_command", "rhyloc.MotorCommand"),
    ("/safe_mode", "rhyloc.SafeMode"),
    ("/faults", "rhyloc.Fault"),
    ("/policy", "rhyloc.Policy"),
];

/// A deploy log being written.
pub struct McapLog {
    rec: Recorder,
    model: RobotModel,
    terrain: Terrain,
    /// Made at the first period with a true state (the ground drawn around it).
    view: Option<RobotView>,
}

impl McapLog {
    /// A recording to `sinks` (a log is written to `PATH.tmp` and renamed into place by
    /// [`McapLog::finish`]) for `model` on `terrain`.
    pub fn create(sinks: &Sinks, model: &RobotModel, terrain: Terrain) -> Result<Self, Error> {
        Ok(McapLog {
            rec: Recorder::open(sinks, &TOPICS)?,
            model: model.clone(),
            terrain,
            view: None,
        })
    }

    fn write<T: serde::Serialize>(&self, topic: &str, t_s: f64, msg: &T) {
        self.rec.json(topic, t_s, msg);
    }

    /// The live server's URL, if there is one.
    pub fn live_url(&self) -> Option<String> {
        self.rec.live_url()
    }

    /// Stops a live server; writes a log's summary section and moves it into place.
    pub fn finish(self) -> Result<Option<PathBuf>, Error> {
        self.rec.finish()
    }
}

/// Writes what one control period did: notices and a safe-mode entry on `/faults` and
/// `/safe_mode`; once there is a frame, the true and estimated base pose, joints, IMU,
/// velocities, rhythm, contacts, command, motor commands and, when the policy acted, its
/// observation and action (`/policy`, with the rhythm and q̂ it started the period with
/// recoverable from the previous message).
pub fn write_period(l: &mut McapLog, p: &Period) {
    let t = p.t_s;
    for n in p.notices {
        let msg = match n {
            Notice::StaleOrMissingFrame { age_ms } => {
                serde_json::json!({"kind": "stale-or-missing-frame", "age_ms": age_ms})
            }
            Notice::ImuDropped => serde_json::json!({"kind": "imu-dropped"}),
        };
        l.write("/faults", t, &msg);
    }
    if let Some(e) = p.safe_mode_entered {
        l.write(
            "/safe_mode",
            t,
            &serde_json::json!({"t_s": e.t_s, "reason": e.reason}),
        );
    }
    let Some((f, imu, est)) = p.sensed else {
        return;
    };
    let qi = imu.orientation();
    let estimated = Estimated {
        pose_world: nalgebra::Isometry3::from_parts(est.pos_world.into(), qi),
        vel_body_mps: est.vel_body,
    };
    // Without a true state (a hardware driver) the robot is drawn where it is estimated,
    // with the measured joint angles and the rhythm's contacts.
    let drawn = p.truth.copied().unwrap_or_else(|| {
        let pe = est.pos_world.cast::<f32>();
        let qe = qi.cast::<f32>();
        let vb = est.vel_body.cast::<f32>();
        crate::sim::RobotState {
            time_s: t,
            base_pos_world_m: rapier3d::prelude::Vector::new(pe.x, pe.y, pe.z),
            base_rot_world: rapier3d::prelude::Rotation::from_xyzw(qe.i, qe.j, qe.k, qe.w),
            base_lin_vel_body: rapier3d::prelude::Vector::new(vb.x, vb.y, vb.z),
            q_rad: f.q_rad,
            foot_contact: p.runtime.rhythm().stance_all(),
            ..Default::default()
        }
    });
    let view = l.view.get_or_insert_with(|| {
        let at = [drawn.base_pos_world_m.x, drawn.base_pos_world_m.y];
        RobotView::new(&l.rec, &l.model, &l.terrain, at, t)
    });
    view.write(&l.rec, t, &drawn, p.command, Some(estimated));
    let mut joints = serde_json::json!({
        "stamp_s": f.stamp_s, "q_rad": f.q_rad, "qd_rad_s": f.qd_rad_s,
        "q_hat_rad": p.runtime.q_hat(),
    });
    let vb = est.vel_body;
    let ve = qi * vb;
    let mut vel = serde_json::json!({
        "est_world": [ve.x, ve.y, ve.z], "est_body": [vb.x, vb.y, vb.z], "est_body_x": vb.x,
    });
    if let Some(truth) = p.truth {
        joints["q_true_rad"] = serde_json::json!(truth.q_rad);
        joints["tau_nm"] = serde_json::json!(truth.tau_nm);
        let vt = truth.base_lin_vel_world;
        vel["true_world"] = serde_json::json!([vt.x, vt.y, vt.z]);
        vel["true_body_x"] = serde_json::json!(truth.base_lin_vel_body.x);
    }
    if let Some(v2) = est.vel_body_no_rg {
        vel["est_no_rg_body_x"] = serde_json::json!(v2.x);
    }
    l.write("/joint_states", t, &joints);
    l.write("/imu", t, imu);
    l.write("/velocity", t, &vel);
    let rhythm = p.runtime.rhythm();
    l.write(
        "/rhythm",
        t,
        &serde_json::json!({"phase_rad": rhythm.phase, "freq_hz": rhythm.freq_hz}),
    );
    let mut contacts = serde_json::json!({"rg": rhythm.stance_all()});
    if let Some(truth) = p.truth {
        contacts["true"] = serde_json::json!(truth.foot_contact);
    }
    l.write("/contacts", t, &contacts);
    let c = p.command;
    l.write(
        "/command",
        t,
        &serde_json::json!({"vx": c[0], "vy": c[1], "wz": c[2]}),
    );
    l.write("/motor_command", t, p.motor);
    if let (Some(obs), Some(action)) = (p.obs, p.action) {
        l.write(
            "/policy",
            t,
            &serde_json::json!({"obs": obs, "action": action}),
        );
    }
}
