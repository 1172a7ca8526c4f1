//! A long run under random faults (`deploy --sim --random-faults N --rearm-after S`): the
//! fault schedule, and the report of what each fault did — whether the checker caught it
//! (a safe-mode entry with the fault's reason while it lasted), the safe-mode entries by
//! reason, the re-arms, and the process's resident memory over the run.

use std::collections::BTreeMap;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::mock::{FAULT_KINDS, Fault};
use super::period::SafeModeEvent;
use crate::robot::NUM_JOINTS;

/// The first random fault starts after this long (s): the robot is walking by then.
pub const FIRST_FAULT_S: f64 = 3.0;
/// Faults per minute `--random-faults` takes: one per slot of 60 / N s, each slot long
/// enough for the longest fault, a re-arm and the walk starting again.
pub const MAX_FAULTS_PER_MIN: f64 = 6.0;
/// A fault starts within this fraction of its slot.
const START_SPREAD: f64 = 0.25;
/// How long after a fault ends its safe-mode entry may come (s): the checker's longest
/// wait (10 periods of a stuck encoder) and a margin.
pub const CATCH_WITHIN_S: f64 = 0.2;
/// Every this long (s of driver time) the resident memory is sampled.
pub const RSS_EVERY_S: f64 = 60.0;

/// Durations (s) of each random fault kind, in [`FAULT_KINDS`] order, each longer than
/// the checker's limit for it (5 periods of a lost IMU, 3 of a stale frame, 10 of a stuck
/// encoder; a corrupt frame or a silent motor at once).
const DURATION_S: [[f64; 2]; 5] = [[0.1, 1.0], [0.2, 2.0], [0.1, 1.0], [0.01, 0.1], [0.1, 2.0]];
/// Extra latency of a random spike (ms): with 16–28 ms of its own, frames older than the
/// 50 ms limit.
const SPIKE_MS: [f64; 2] = [40.0, 200.0];

/// The safe-mode reasons by what their text says, and the fault kind each answers.
const REASONS: [(&str, &str, Option<&str>); 8] = [
    (
        "does not answer",
        "motor does not answer",
        Some("motor-silent"),
    ),
    ("driver:", "driver fault", None),
    ("stuck", "encoder stuck", Some("encoder-stuck")),
    (
        "non-finite sensor",
        "non-finite sensor value",
        Some("nan-frame"),
    ),
    ("IMU lost", "IMU lost", Some("imu-drop")),
    ("stale", "frames stale or missing", Some("latency-spike")),
    (
        "no sensor frame",
        "frames stale or missing",
        Some("latency-spike"),
    ),
    ("beyond its limits", "joint beyond its limits", None),
];

/// A safe-mode reason's category (the reason itself when none matches).
pub fn reason_category(reason: &str) -> String {
    REASONS
        .iter()
        .find(|(pat, _, _)| reason.contains(pat))
        .map_or(reason.to_string(), |(_, c, _)| c.to_string())
}

/// The fault kind a reason answers.
fn reason_kind(reason: &str) -> Option<&'static str> {
    REASONS
        .iter()
        .find(|(pat, _, _)| reason.contains(pat))
        .and_then(|(_, _, k)| *k)
}

/// `per_min` faults a minute over `duration_s`, one per slot from [`FIRST_FAULT_S`], the
/// kinds in turn in a shuffled order, joints, durations and spikes drawn from `seed`.
pub fn random_schedule(per_min: f64, duration_s: f64, seed: u64) -> Vec<Fault> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x50A4);
    let slot_s = 60.0 / per_min;
    let mut order: Vec<usize> = (0..FAULT_KINDS.len()).collect();
    let mut out = Vec::new();
    for k in 0.. {
        let at_s = FIRST_FAULT_S + k as f64 * slot_s + rng.random_range(0.0..START_SPREAD) * slot_s;
        if at_s >= duration_s {
            break;
        }
        if k % FAULT_KINDS.len() == 0 {
            order.shuffle(&mut rng);
        }
        let kind = order[k % FAULT_KINDS.len()];
        let [lo, hi] = DURATION_S[kind];
        let for_s = rng.random_range(lo..=hi);
        let joint = rng.random_range(0..NUM_JOINTS);
        out.push(match kind {
            0 => Fault::ImuDrop {
                probability: 1.0,
                at_s,
                for_s,
            },
            1 => Fault::EncoderStuck { joint, at_s, for_s },
            2 => Fault::LatencySpike {
                extra_ms: rng.random_range(SPIKE_MS[0]..=SPIKE_MS[1]),
                at_s,
                for_s,
            },
            3 => Fault::NanFrame { joint, at_s, for_s },
            _ => Fault::MotorSilent { joint, at_s, for_s },
        });
    }
    out
}

/// One fault kind's count.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct KindTally {
    pub kind: &'static str,
    pub injected: usize,
    /// Caught: a safe-mode entry with this kind's reason from its start to
    /// [`CATCH_WITHIN_S`] after its end.
    pub caught: usize,
}

/// What the faults of a run did.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FaultReport {
    pub by_kind: Vec<KindTally>,
    /// Faults no entry answered, as `kind at T s for D s` (at most 20).
    pub missed: Vec<String>,
    /// Safe-mode entries by reason category.
    pub safe_mode_by_reason: BTreeMap<String, usize>,
    pub rearms: usize,
    /// Resident memory (kB) at the start, every [`RSS_EVERY_S`] and at the end: `[t_s, kB]`.
    pub rss_kb: Vec<[f64; 2]>,
}

/// The report of `faults` against the run's safe-mode `entries`.
pub fn report(
    faults: &[Fault],
    entries: &[SafeModeEvent],
    rearms: usize,
    rss_kb: Vec<[f64; 2]>,
) -> FaultReport {
    let caught = |f: &Fault| {
        let (at, len) = f.window_s();
        entries.iter().any(|e| {
            e.t_s >= at
                && e.t_s <= at + len + CATCH_WITHIN_S
                && reason_kind(&e.reason) == Some(f.kind())
        })
    };
    let by_kind = FAULT_KINDS
        .iter()
        .map(|k| {
            let of: Vec<&Fault> = faults.iter().filter(|f| f.kind() == *k).collect();
            KindTally {
                kind: k,
                injected: of.len(),
                caught: of.iter().filter(|f| caught(f)).count(),
            }
        })
        .collect();
    let missed = faults
        .iter()
        .filter(|f| !caught(f))
        .take(20)
        .map(|f| {
            let (at, len) = f.window_s();
            format!("{} at {at:.2} s for {len:.2} s", f.kind())
        })
        .collect();
    let mut safe_mode_by_reason = BTreeMap::new();
    for e in entries {
        *safe_mode_by_reason
            .entry(reason_category(&e.reason))
            .or_insert(0) += 1;
    }
    FaultReport {
        by_kind,
        missed,
        safe_mode_by_reason,
        rearms,
        rss_kb,
    }
}

/// This process's resident memory (kB), from /proc/self/status; `None` elsewhere.
pub fn rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_takes_every_kind_in_turn_inside_its_slots() {
        let f = random_schedule(6.0, 60.0, 3);
        // Slots of 10 s from 3 s: starts at 3–5.5, 13–15.5, …, 53–55.5 s.
        assert_eq!(f.len(), 6);
        let kinds: std::collections::BTreeSet<&str> = f[..5].iter().map(Fault::kind).collect();
        assert_eq!(kinds.len(), 5, "{f:?}");
        for (k, fault) in f.iter().enumerate() {
            let (at, len) = fault.window_s();
            let slot = FIRST_FAULT_S + 10.0 * k as f64;
            assert!(at >= slot && at < slot + 2.5, "{fault:?}");
            assert!((0.01..=2.0).contains(&len), "{fault:?}");
        }
        assert_eq!(f, random_schedule(6.0, 60.0, 3));
        assert_ne!(f, random_schedule(6.0, 60.0, 4));
    }

    #[test]
    fn an_entry_catches_the_fault_whose_reason_it_gives_while_it_lasts() {
        let faults = [
            Fault::MotorSilent {
                joint: 2,
                at_s: 10.0,
                for_s: 0.5,
            },
            Fault::EncoderStuck {
                joint: 1,
                at_s: 20.0,
                for_s: 0.3,
            },
        ];
        let e = |t_s: f64, reason: &str| SafeModeEvent {
            t_s,
            reason: reason.into(),
        };
        let entries = [
            e(10.0, "driver: motor FR_knee does not answer"),
            // Within the window, but another fault's reason: not a catch.
            e(20.1, "IMU lost for 6 periods"),
        ];
        let r = report(&faults, &entries, 1, Vec::new());
        assert_eq!(r.by_kind[4].caught, 1);
        assert_eq!(r.by_kind[1].injected, 1);
        assert_eq!(r.by_kind[1].caught, 0);
        assert_eq!(r.missed, ["encoder-stuck at 20.00 s for 0.30 s"]);
        assert_eq!(r.safe_mode_by_reason["motor does not answer"], 1);
        assert_eq!(r.safe_mode_by_reason["IMU lost"], 1);
    }
}
