//! The deploy log: an MCAP file (the `mcap` crate) of JSON messages with JSON-schema
//! channels, so Foxglove shows the base pose (`foxglove.FrameTransform`) and plots the rest.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use serde::Serialize;

use crate::error::Error;

/// Every topic the deploy loop writes, with its schema name.
pub const TOPICS: [(&str, &str); 11] = [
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
