//! What the deploy command line and its files say: `--command`, `--schedule` files,
//! `--drag`, `--fault`. Each bad value is refused with the flag (or file and line) and why.

use std::path::Path;

use super::mock::{Drag, Fault};
use crate::error::Error;
use crate::robot::{self, LEG_NAMES, NUM_JOINTS};

/// A command from a schedule: from `t_s` on, (v̂x, v̂y, ω̂z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimedCommand {
    pub t_s: f64,
    pub command: [f32; 3],
}

/// How long a `--fault nan-frame` lasts (s): one control period.
pub const NAN_FRAME_S: f64 = 0.01;
/// How long a `--fault motor-silent` lasts (s).
pub const MOTOR_SILENT_S: f64 = 1.0;

/// Parses `--fault` values: `imu-drop:P` (the whole run), `encoder-stuck:JOINT[@T]` (JOINT
/// an index 0–11 or a name like FR_knee; from T, default 3 s, to the end),
/// `latency-spike:MS[@T]` (for 1 s from T, default 5 s), `nan-frame:JOINT[@T]` (one frame
/// at T, default 3 s), `motor-silent:JOINT[@T]` (for [`MOTOR_SILENT_S`] from T, default 3 s).
pub fn parse_fault(s: &str) -> Result<Fault, Error> {
    let bad = |m: String| Error::invalid(format!("fault {s}"), m);
    let (kind, arg) = s.split_once(':').ok_or_else(|| {
        bad(
            "expected KIND:VALUE (imu-drop:P, encoder-stuck:JOINT, latency-spike:MS, \
             nan-frame:JOINT, motor-silent:JOINT)"
                .into(),
        )
    })?;
    let (value, at) = match arg.split_once('@') {
        Some((v, t)) => match t.parse::<f64>() {
            Ok(at) if at.is_finite() && at >= 0.0 => (v, Some(at)),
            Ok(_) => {
                return Err(bad(format!(
                    "time '{t}' must be a finite number of seconds ≥ 0"
                )));
            }
            Err(_) => return Err(bad(format!("time '{t}' is not a number"))),
        },
        None => (arg, None),
    };
    let num = |v: &str| {
        v.parse::<f64>()
            .map_err(|_| bad(format!("'{v}' is not a number")))
    };
    match kind {
        "imu-drop" => {
            if at.is_some() {
                return Err(bad(
                    "imu-drop takes no @T: it drops frames from the start".into()
                ));
            }
            let p = num(value)?;
            if !(0.0..=1.0).contains(&p) {
                return Err(bad(format!("probability must be in [0, 1], got {p}")));
            }
            Ok(Fault::ImuDrop {
                probability: p,
                at_s: 0.0,
                for_s: f64::INFINITY,
            })
        }
        "encoder-stuck" | "nan-frame" | "motor-silent" => {
            let joint = match value.parse::<usize>() {
                Ok(j) if j < NUM_JOINTS => j,
                Ok(j) => return Err(bad(format!("joint index must be 0–11, got {j}"))),
                Err(_) => joint_index(value).ok_or_else(|| {
                    bad(format!(
                        "unknown joint '{value}' (0–11 or LEG_ROLE like FR_knee)"
                    ))
                })?,
            };
            let at_s = at.unwrap_or(3.0);
            Ok(match kind {
                "encoder-stuck" => Fault::EncoderStuck {
                    joint,
                    at_s,
                    for_s: f64::INFINITY,
                },
                "nan-frame" => Fault::NanFrame {
                    joint,
                    at_s,
                    for_s: NAN_FRAME_S,
                },
                _ => Fault::MotorSilent {
                    joint,
                    at_s,
                    for_s: MOTOR_SILENT_S,
                },
            })
        }
        "latency-spike" => {
            let ms = num(value)?;
            if !(0.0..=1000.0).contains(&ms) {
                return Err(bad(format!(
                    "extra latency must be in [0, 1000] ms, got {ms}"
                )));
            }
            Ok(Fault::LatencySpike {
                extra_ms: ms,
                at_s: at.unwrap_or(5.0),
                for_s: 1.0,
            })
        }
        other => Err(bad(format!(
            "unknown fault '{other}' ({})",
            super::mock::FAULT_KINDS.join(", ")
        ))),
    }
}

/// `FR_knee` → 2, etc.
pub fn joint_index(name: &str) -> Option<usize> {
    let (leg, role) = name.split_once('_')?;
    let l = LEG_NAMES.iter().position(|n| n.eq_ignore_ascii_case(leg))?;
    let r = robot::JOINT_ROLES
        .iter()
        .position(|n| n.eq_ignore_ascii_case(role))?;
    Some(l * robot::JOINTS_PER_LEG + r)
}

/// Parses `--drag FX,FY@T0-T1` (N, world frame; s).
pub fn parse_drag(s: &str) -> Result<Drag, Error> {
    let bad = || {
        Error::invalid(
            format!("drag {s}"),
            "expected FX,FY@T0-T1 (newtons, seconds)",
        )
    };
    let (f, t) = s.split_once('@').ok_or_else(bad)?;
    let (fx, fy) = f.split_once(',').ok_or_else(bad)?;
    let (t0, t1) = t.split_once('-').ok_or_else(bad)?;
    let p = |v: &str| v.trim().parse::<f64>().ok().filter(|x| x.is_finite());
    let (fx, fy, t0, t1) = (
        p(fx).ok_or_else(bad)?,
        p(fy).ok_or_else(bad)?,
        p(t0).ok_or_else(bad)?,
        p(t1).ok_or_else(bad)?,
    );
    if t1 <= t0 || t0 < 0.0 {
        return Err(Error::invalid(format!("drag {s}"), "needs 0 ≤ T0 < T1"));
    }
    Ok(Drag {
        force_world_n: [fx, fy],
        from_s: t0,
        to_s: t1,
    })
}

/// Parses `--command vx,vy,wz`.
pub fn parse_command(s: &str) -> Result<[f32; 3], Error> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            Error::invalid(
                format!("command {s}"),
                "expected vx,vy,wz (m/s, m/s, rad/s)",
            )
        })?;
    match v[..] {
        [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok([a, b, c]),
        _ => Err(Error::invalid(
            format!("command {s}"),
            "expected three numbers vx,vy,wz",
        )),
    }
}

/// Reads a schedule: one `t vx vy wz` per line (spaces or commas), `#` comments, times
/// increasing from 0.
pub fn read_schedule(path: &Path) -> Result<Vec<TimedCommand>, Error> {
    let text = crate::files::read_text(path, "cannot read schedule")?;
    parse_schedule(&text, &path.display().to_string())
}

/// [`read_schedule`] of a schedule's text; `file` names it in messages.
pub fn parse_schedule(text: &str, file: &str) -> Result<Vec<TimedCommand>, Error> {
    let file = file.to_string();
    let mut out: Vec<TimedCommand> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = |m: &str| Error::Config {
            file: file.clone(),
            msg: format!("line {}: {m}", n + 1),
        };
        let v: Vec<f64> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad("expected numbers: t vx vy wz"))?;
        let [t, vx, vy, wz] = v[..] else {
            return Err(bad("expected four numbers: t vx vy wz"));
        };
        if !v.iter().all(|x| x.is_finite()) || t < 0.0 {
            return Err(bad("times must be ≥ 0 and values finite"));
        }
        if out.last().is_some_and(|p| t <= p.t_s) {
            return Err(bad("times must increase"));
        }
        out.push(TimedCommand {
            t_s: t,
            command: [vx as f32, vy as f32, wz as f32],
        });
    }
    match out.first() {
        None => Err(Error::Config {
            file,
            msg: "no commands".into(),
        }),
        Some(f) if f.t_s > 0.0 => {
            let mut v = vec![TimedCommand {
                t_s: 0.0,
                command: [0.0; 3],
            }];
            v.extend(out);
            Ok(v)
        }
        _ => Ok(out),
    }
}

/// The command in force at `t_s` (zero before the first).
pub fn command_at(schedule: &[TimedCommand], t_s: f64) -> [f32; 3] {
    schedule
        .iter()
        .rev()
        .find(|c| c.t_s <= t_s + 1e-9)
        .map_or([0.0; 3], |c| c.command)
}
