//! TensorBoard event files, written as TensorFlow's record writer writes them, so that
//! `tensorboard --logdir runs/` shows a run's curves while it trains: a file named
//! `events.out.tfevents.<unix s>.<host>.<pid>.rhyloc` of records, each
//! `u64 length (LE) · u32 masked CRC-32C of the length · data · u32 masked CRC-32C of the
//! data`, where data is an `Event` protobuf (tensorflow/core/util/event.proto) and the
//! first one names the file version `brain.Event:2`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::Error;

/// `tensorflow.Event` (fields 1, 2, 3 and 5 of event.proto).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Event {
    /// Seconds since the Unix epoch.
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    #[prost(int64, tag = "2")]
    pub step: i64,
    #[prost(string, optional, tag = "3")]
    pub file_version: Option<String>,
    #[prost(message, optional, tag = "5")]
    pub summary: Option<Summary>,
}

/// `tensorflow.Summary`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Summary {
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<SummaryValue>,
}

/// `tensorflow.Summary.Value` with its `simple_value` (a oneof member: written even when
/// 0, which an optional field does and a plain proto3 float would not).
#[derive(Clone, PartialEq, prost::Message)]
pub struct SummaryValue {
    #[prost(string, tag = "1")]
    pub tag: String,
    #[prost(float, optional, tag = "2")]
    pub simple_value: Option<f32>,
}

/// The version string of the first record.
pub const FILE_VERSION: &str = "brain.Event:2";

/// CRC-32C (Castagnoli: reflected polynomial 0x82F63B78, initial and final XOR all ones).
pub fn crc32c(data: &[u8]) -> u32 {
    const POLY: u32 = 0x82F6_3B78;
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ POLY
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// The record format's masked CRC: rotated right by 15 bits plus 0xa282ead8.
pub fn masked_crc32c(data: &[u8]) -> u32 {
    crc32c(data).rotate_right(15).wrapping_add(0xa282_ead8)
}

/// One framed record.
pub fn record(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc32c(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc32c(data).to_le_bytes());
    out
}

fn unix_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "localhost".into())
}

/// An event file being appended to; each [`EventWriter::scalars`] call is flushed, so
/// TensorBoard sees it at once.
pub struct EventWriter {
    file: BufWriter<File>,
    path: PathBuf,
}

impl EventWriter {
    /// A new event file in `dir` (a run's folder: TensorBoard names the run after it).
    pub fn create(dir: &Path) -> Result<Self, Error> {
        let name = format!(
            "events.out.tfevents.{:010}.{}.{}.rhyloc",
            unix_s() as u64,
            hostname(),
            std::process::id()
        );
        let path = dir.join(name);
        let f = File::create(&path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            what: "cannot create TensorBoard event file".into(),
            source: e,
        })?;
        let mut w = EventWriter {
            file: BufWriter::new(f),
            path,
        };
        w.write(&Event {
            wall_time: unix_s(),
            step: 0,
            file_version: Some(FILE_VERSION.into()),
            summary: None,
        })?;
        Ok(w)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&mut self, e: &Event) -> Result<(), Error> {
        let data = prost::Message::encode_to_vec(e);
        let io = |e: std::io::Error| Error::Io {
            path: self.path.display().to_string(),
            what: "cannot write TensorBoard event file".into(),
            source: e,
        };
        self.file.write_all(&record(&data)).map_err(io)?;
        self.file.flush().map_err(io)
    }

    /// One event at `step` holding every (tag, value) as a scalar.
    pub fn scalars(&mut self, step: i64, values: &[(String, f64)]) -> Result<(), Error> {
        let value = values
            .iter()
            .map(|(tag, v)| SummaryValue {
                tag: tag.clone(),
                simple_value: Some(*v as f32),
            })
            .collect();
        self.write(&Event {
            wall_time: unix_s(),
            step,
            file_version: None,
            summary: Some(Summary { value }),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_gives_the_published_check_value() {
        // The CRC catalogue's check value of CRC-32/ISCSI: crc("123456789").
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(b""), 0);
    }
}
