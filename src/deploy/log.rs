//! The deploy log: an MCAP file (the `mcap` crate) of JSON messages with JSON-schema
//! channels, so Foxglove shows the base pose (`foxglove.FrameTransform`) and plots the rest.
//! [`write_period`] writes one control period; `/policy` holds the observation and the
//! action, so a log can be replayed against an exported policy.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use serde::Serialize;

use super::Period;
use super::safety::Notice;
use crate::error::Error;

/// Every topic the deploy loop writes, with its schema name.
pub const TOPICS: [(&str, &str); 12] = [
    ("/tf", "foxglove.FrameTransform"),
    ("/tf_estimated", "foxglove.FrameTransform"),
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

const FRAME_TRANSFORM_SCHEMA: &str = r#"{"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#;

/// A permissive JSON schema for our own messages: an object whose fields Foxglove can plot.
fn object_schema(title: &str) -> String {
    format!(r#"{{"title":"{title}","type":"object"}}"#)
}

#[derive(Serialize)]
pub struct Timestamp {
    pub sec: u64,
    pub nsec: u32,
}

impl Timestamp {
    pub fn of(t_s: f64) -> Self {
        let ns = (t_s.max(0.0) * 1e9).round() as u64;
        Timestamp {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Serialize)]
pub struct Xyz {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Serialize)]
pub struct Quat {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

/// `foxglove.FrameTransform`.
#[derive(Serialize)]
pub struct FrameTransform {
    pub timestamp: Timestamp,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Xyz,
    pub rotation: Quat,
}

/// An MCAP writer with one channel per topic of [`TOPICS`].
pub struct McapLog {
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<&'static str, u16>,
    sequence: u32,
    tmp: PathBuf,
    path: PathBuf,
}

impl McapLog {
    /// Creates `path` (written to `path.tmp` and renamed into place by [`McapLog::finish`]).
    pub fn create(path: &Path) -> Result<Self, Error> {
        let file = path.display().to_string();
        let mcap_err = |e: mcap::McapError| Error::Config {
            file: file.clone(),
            msg: format!("MCAP: {e}"),
        };
        let tmp = path.with_extension("mcap.tmp");
        let f = File::create(&tmp).map_err(|e| Error::Io {
            path: tmp.display().to_string(),
            what: "cannot create log".into(),
            source: e,
        })?;
        let mut writer = mcap::WriteOptions::new()
            .profile("")
            .create(BufWriter::new(f))
            .map_err(mcap_err)?;
        let mut channels = BTreeMap::new();
        let mut schemas: BTreeMap<&str, u16> = BTreeMap::new();
        for (topic, schema) in TOPICS {
            let id = match schemas.get(schema) {
                Some(&id) => id,
                None => {
                    let data = if schema == "foxglove.FrameTransform" {
                        FRAME_TRANSFORM_SCHEMA.to_string()
                    } else {
                        object_schema(schema)
                    };
                    let id = writer
                        .add_schema(schema, "jsonschema", data.as_bytes())
                        .map_err(mcap_err)?;
                    schemas.insert(schema, id);
                    id
                }
            };
            let ch = writer
                .add_channel(id, topic, "json", &BTreeMap::new())
                .map_err(mcap_err)?;
            channels.insert(topic, ch);
        }
        Ok(McapLog {
            writer,
            channels,
            sequence: 0,
            tmp,
            path: path.to_path_buf(),
        })
    }

    /// Writes `msg` as JSON on `topic` at time `t_s` (simulated seconds).
    pub fn write<T: Serialize>(&mut self, topic: &str, t_s: f64, msg: &T) -> Result<(), Error> {
        let channel_id = *self
            .channels
            .get(topic)
            .unwrap_or_else(|| panic!("topic {topic} is not in TOPICS"));
        let data = serde_json::to_vec(msg).expect("log messages serialise");
        let ns = (t_s.max(0.0) * 1e9).round() as u64;
        self.sequence += 1;
        self.writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id,
                    sequence: self.sequence,
                    log_time: ns,
                    publish_time: ns,
                },
                &data,
            )
            .map_err(|e| Error::Config {
                file: self.path.display().to_string(),
                msg: format!("MCAP: {e}"),
            })
    }

    /// Writes the summary section and moves the file into place.
    pub fn finish(mut self) -> Result<PathBuf, Error> {
        let file = self.path.display().to_string();
        self.writer.finish().map_err(|e| Error::Config {
            file: file.clone(),
            msg: format!("MCAP: {e}"),
        })?;
        let io = |what: &str, e: std::io::Error| Error::Io {
            path: file.clone(),
            what: what.into(),
            source: e,
        };
        let f = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| io("cannot write log", e.into_error()))?;
        f.sync_all().map_err(|e| io("cannot flush log", e))?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| Error::Io {
            path: file,
            what: "cannot rename log into place".into(),
            source: e,
        })?;
        Ok(self.path)
    }
}

/// Writes what one control period did: notices and a safe-mode entry on `/faults` and
/// `/safe_mode`; once there is a frame, the true and estimated base pose, joints, IMU,
/// velocities, rhythm, contacts, command, motor commands and, when the policy acted, its
/// observation and action (`/policy`, with the rhythm and q̂ it started the period with
/// recoverable from the previous message).
pub fn write_period(l: &mut McapLog, p: &Period) -> Result<(), Error> {
    let t = p.t_s;
    for n in p.notices {
        let msg = match n {
            Notice::StaleOrMissingFrame { age_ms } => {
                serde_json::json!({"kind": "stale-or-missing-frame", "age_ms": age_ms})
            }
            Notice::ImuDropped => serde_json::json!({"kind": "imu-dropped"}),
        };
        l.write("/faults", t, &msg)?;
    }
    if let Some(e) = p.safe_mode_entered {
        l.write(
            "/safe_mode",
            t,
            &serde_json::json!({"t_s": e.t_s, "reason": e.reason}),
        )?;
    }
    let Some((f, imu, est)) = p.sensed else {
        return Ok(());
    };
    let qi = super::quat_of(imu);
    let rotation = Quat {
        x: qi.i,
        y: qi.j,
        z: qi.k,
        w: qi.w,
    };
    if let Some(truth) = p.truth {
        let (pos, r) = (truth.base_pos_world_m, truth.base_rot_world);
        l.write(
            "/tf",
            t,
            &FrameTransform {
                timestamp: Timestamp::of(t),
                parent_frame_id: "world".into(),
                child_frame_id: "base".into(),
                translation: Xyz {
                    x: pos.x as f64,
                    y: pos.y as f64,
                    z: pos.z as f64,
                },
                rotation: Quat {
                    x: r.x as f64,
                    y: r.y as f64,
                    z: r.z as f64,
                    w: r.w as f64,
                },
            },
        )?;
    }
    let pe = est.pos_world;
    l.write(
        "/tf_estimated",
        t,
        &FrameTransform {
            timestamp: Timestamp::of(t),
            parent_frame_id: "world".into(),
            child_frame_id: "base_estimated".into(),
            translation: Xyz {
                x: pe.x,
                y: pe.y,
                z: pe.z,
            },
            rotation,
        },
    )?;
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
    l.write("/joint_states", t, &joints)?;
    l.write("/imu", t, imu)?;
    l.write("/velocity", t, &vel)?;
    let rhythm = p.runtime.rhythm();
    l.write(
        "/rhythm",
        t,
        &serde_json::json!({"phase_rad": rhythm.phase, "freq_hz": rhythm.freq_hz}),
    )?;
    let mut contacts = serde_json::json!({"rg": rhythm.stance_all()});
    if let Some(truth) = p.truth {
        contacts["true"] = serde_json::json!(truth.foot_contact);
    }
    l.write("/contacts", t, &contacts)?;
    let c = p.command;
    l.write(
        "/command",
        t,
        &serde_json::json!({"vx": c[0], "vy": c[1], "wz": c[2]}),
    )?;
    l.write("/motor_command", t, p.motor)?;
    if let (Some(obs), Some(action)) = (p.obs, p.action) {
        l.write(
            "/policy",
            t,
            &serde_json::json!({"obs": obs, "action": action}),
        )?;
    }
    Ok(())
}
