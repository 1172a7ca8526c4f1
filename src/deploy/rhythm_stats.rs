//! What the rhythm did over a deploy, as the paper's Fig. 7 reads it: each leg's RG
//! frequency in stance and in swing, the share of time legs spend in swing, and the share of
//! time no foot touches the ground (flight) — over the whole run, before a marked window
//! (`--drag`) and inside it — plus the trace `--plot` draws. The loop stops adding periods
//! once the robot has fallen.

use std::path::Path;

use serde::Serialize;

use crate::error::Error;
use crate::plot::{Panel, Series, save_png};
use crate::rhythm::Rhythm;
use crate::robot::{LEG_NAMES, NUM_LEGS};
use crate::stride::StrideSums;

/// Size of the `--plot` figure (pixels).
const PLOT_W: u32 = 1400;
const PLOT_H: u32 = 520;
/// Height of a leg's swing bar in the gait diagram (rows are 1 apart).
const SWING_BAR: f64 = 0.8;

/// The rhythm over one stretch of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RhythmShare {
    /// Mean RG frequency over legs and periods (Hz).
    pub freq_hz: f64,
    /// Mean frequency of the legs in swing, φ ∈ [π, 2π) (Hz; NaN if none was).
    pub freq_swing_hz: f64,
    /// Mean frequency of the legs in stance, φ ∈ [0, π) (Hz; NaN if none was).
    pub freq_stance_hz: f64,
    /// Share of leg-periods in swing (0.5 for a rhythm that spends as long in each half).
    pub swing_share: f64,
    /// Share of periods with no foot on the ground by the simulator's contacts; `None`
    /// on a driver without ground truth.
    pub flight_share: Option<f64>,
    /// Touchdowns per second per leg by the simulator's contacts (`stride`'s rule: a
    /// contact after at least 30 ms in the air); `None` without ground truth.
    pub footfall_frequency_hz: Option<f64>,
    /// Share of leg-periods whose RG frequency sits at a bound of its map.
    pub rg_bound_share: f64,
    /// Mean true forward speed of the base (body frame x, m/s) over the stretch; `None`
    /// without ground truth. Under a pull it tells a rhythm that follows the command
    /// from one that follows the speed.
    pub mean_speed_mps: Option<f64>,
}

/// A running mean of the true forward speed (m/s).
#[derive(Clone, Copy, Debug, Default)]
struct SpeedSum {
    sum_mps: f64,
    n: usize,
}

impl SpeedSum {
    fn push(&mut self, v: Option<f64>) {
        if let Some(v) = v {
            self.sum_mps += v;
            self.n += 1;
        }
    }

    fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum_mps / self.n as f64)
    }
}

impl RhythmShare {
    fn of((sums, speed): &(StrideSums, SpeedSum)) -> Option<Self> {
        let m = sums.measures();
        Some(RhythmShare {
            freq_hz: m.rg_frequency_hz?,
            freq_swing_hz: m.rg_frequency_swing_hz?,
            freq_stance_hz: m.rg_frequency_stance_hz?,
            swing_share: m.swing_share?,
            flight_share: m.flight_share,
            footfall_frequency_hz: m.footfall_frequency_hz,
            rg_bound_share: m.rg_bound_share?,
            mean_speed_mps: speed.mean(),
        })
    }
}

/// One period of the trace: time, each leg's frequency and whether it swings.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t_s: f64,
    freq_hz: [f32; NUM_LEGS],
    swing: [bool; NUM_LEGS],
}

/// Collects the rhythm of every scored period (see [`RhythmShare`]).
#[derive(Clone, Debug)]
pub struct RhythmStats {
    window_s: Option<[f64; 2]>,
    all: (StrideSums, SpeedSum),
    before: (StrideSums, SpeedSum),
    marked: (StrideSums, SpeedSum),
    /// Every period's rhythm, for the plot; kept only when asked ([`Self::keeping_trace`]),
    /// so a long run's memory stays flat.
    trace: Option<Vec<Sample>>,
}

/// The rhythm over the run, before the marked window and inside it (all absent for a
/// mode without a rhythm generator).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RhythmReport {
    pub run: Option<RhythmShare>,
    /// From the start of scoring to the window's start (`--drag` only).
    pub before_window: Option<RhythmShare>,
    /// Inside the window (`--drag` only).
    pub in_window: Option<RhythmShare>,
}

impl RhythmStats {
    /// Stats for a run of periods `dt_s` apart whose RG map spans `f_range_hz` = [f_min,
    /// f_max] and whose marked window (s) is `window_s`.
    pub fn new(window_s: Option<[f64; 2]>, dt_s: f64, f_range_hz: [f32; 2]) -> Self {
        let sums = (StrideSums::new(dt_s, f_range_hz), SpeedSum::default());
        RhythmStats {
            window_s,
            all: sums,
            before: sums,
            marked: sums,
            trace: None,
        }
    }

    /// The same, keeping every period's rhythm for [`Self::save_plot`].
    pub fn keeping_trace(mut self) -> Self {
        self.trace = Some(Vec::new());
        self
    }

    /// Adds one period at `t_s` with the rhythm after the action, and the true foot
    /// contacts and forward speed (body frame x, m/s) if the driver knows them.
    pub fn push(
        &mut self,
        t_s: f64,
        rhythm: &Rhythm,
        feet_down: Option<&[bool; NUM_LEGS]>,
        vx_true_mps: Option<f64>,
    ) {
        let rg = Some((&rhythm.phase, &rhythm.freq_hz));
        let add = |(sums, speed): &mut (StrideSums, SpeedSum)| {
            sums.push(feet_down, rg);
            speed.push(vx_true_mps);
        };
        add(&mut self.all);
        if let Some([a, b]) = self.window_s {
            if t_s < a {
                add(&mut self.before);
            } else if t_s < b {
                add(&mut self.marked);
            }
        }
        if let Some(trace) = self.trace.as_mut() {
            trace.push(Sample {
                t_s,
                freq_hz: rhythm.freq_hz,
                swing: std::array::from_fn(|l| !rhythm.stance(l)),
            });
        }
    }

    pub fn report(&self) -> RhythmReport {
        let windowed = |s| self.window_s.and_then(|_| RhythmShare::of(s));
        RhythmReport {
            run: RhythmShare::of(&self.all),
            before_window: windowed(&self.before),
            in_window: windowed(&self.marked),
        }
    }

    /// Draws the trace: each leg's RG frequency over time, and a gait diagram (a bar where
    /// a leg swings), with the marked window's edges.
    pub fn save_plot(&self, path: &Path) -> Result<(), Error> {
        let trace = self.trace.as_deref().unwrap_or_default();
        let leg_series = |name: &str, y: &dyn Fn(&Sample) -> f64| Series {
            name: name.into(),
            points: trace.iter().map(|s| (s.t_s, y(s))).collect(),
            ..Default::default()
        };
        let mut freq: Vec<Series> = (0..NUM_LEGS)
            .map(|l| leg_series(LEG_NAMES[l], &|s| s.freq_hz[l] as f64))
            .collect();
        let mut gait: Vec<Series> = (0..NUM_LEGS)
            .map(|l| {
                let row = (NUM_LEGS - 1 - l) as f64;
                leg_series(LEG_NAMES[l], &|s| {
                    row + if s.swing[l] { SWING_BAR } else { 0.0 }
                })
            })
            .collect();
        if let Some([a, b]) = self.window_s {
            let f_top = trace.iter().flat_map(|s| s.freq_hz).fold(0.0f32, f32::max) as f64;
            freq.push(window_edges(a, b, 0.0, f_top));
            gait.push(window_edges(a, b, 0.0, NUM_LEGS as f64));
        }
        let panels = [
            Panel {
                title: "RG frequency".into(),
                x_label: "time (s)".into(),
                y_label: "f (Hz)".into(),
                series: freq,
                ..Default::default()
            },
            Panel {
                title: "Swing (raised) per leg, FR at the top".into(),
                x_label: "time (s)".into(),
                y_label: "leg".into(),
                series: gait,
                ..Default::default()
            },
        ];
        save_png(path, &panels, PLOT_W, PLOT_H)
    }
}

/// The window's two edges as one outline from `lo` to `hi`.
fn window_edges(a: f64, b: f64, lo: f64, hi: f64) -> Series {
    Series {
        name: "drag".into(),
        points: vec![(a, lo), (a, hi), (b, hi), (b, lo)],
        ..Default::default()
    }
}

impl std::fmt::Display for RhythmShare {
    /// `f 3.66 Hz (stance 3.60, swing 3.72), swing share 0.50, flight share 0.030, footfalls
    /// 3.52 Hz, speed 0.98 m/s`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "f {:.2} Hz (stance {:.2}, swing {:.2}), swing share {:.2}",
            self.freq_hz, self.freq_stance_hz, self.freq_swing_hz, self.swing_share
        )?;
        if let Some(fl) = self.flight_share {
            write!(f, ", flight share {fl:.3}")?;
        }
        if let Some(ff) = self.footfall_frequency_hz {
            write!(f, ", footfalls {ff:.2} Hz")?;
        }
        if let Some(v) = self.mean_speed_mps {
            write!(f, ", speed {v:.2} m/s")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A phase in swing, φ ∈ [π, 2π).
    const SWING_PHASE: f32 = std::f32::consts::PI + 0.5;

    fn rhythm(freq: [f32; 4], swing: [bool; 4]) -> Rhythm {
        Rhythm {
            phase: swing.map(|s| if s { SWING_PHASE } else { 0.5 }),
            freq_hz: freq,
        }
    }

    #[test]
    fn frequencies_split_by_stance_and_swing_and_windows_apart() {
        let mut s = RhythmStats::new(Some([2.0, 3.0]), 0.5, [0.0, 6.0]);
        // Before: a trot at 3 Hz, diagonal pairs, all feet down at one instant.
        let trot = rhythm([3.0; 4], [true, false, false, true]);
        s.push(1.0, &trot, Some(&[false, true, true, false]), Some(1.0));
        s.push(1.5, &trot, Some(&[true; 4]), Some(1.5));
        // In the window: swing legs at 5 Hz, stance legs at 2 Hz, three legs swinging, and
        // a flight phase.
        let dragged = rhythm([5.0, 5.0, 5.0, 2.0], [true, true, true, false]);
        s.push(2.5, &dragged, Some(&[false; 4]), Some(0.6));
        // After the window: counted in the run only.
        s.push(3.5, &trot, Some(&[true; 4]), Some(1.4));
        let r = s.report();
        let before = r.before_window.unwrap();
        assert_eq!((before.freq_swing_hz, before.freq_stance_hz), (3.0, 3.0));
        assert_eq!(before.swing_share, 0.5);
        assert_eq!(before.flight_share, Some(0.0));
        assert_eq!(before.mean_speed_mps, Some(1.25));
        let w = r.in_window.unwrap();
        assert_eq!((w.freq_swing_hz, w.freq_stance_hz), (5.0, 2.0));
        assert_eq!(w.swing_share, 0.75);
        assert_eq!(w.freq_hz, 17.0 / 4.0);
        assert_eq!(w.flight_share, Some(1.0));
        assert_eq!(w.mean_speed_mps, Some(0.6));
        let run = r.run.unwrap();
        // 4 periods × 4 legs: 2 + 2 + 3 + 2 = 9 swinging.
        assert_eq!(run.swing_share, 9.0 / 16.0);
        assert_eq!(run.flight_share, Some(0.25));
        assert_eq!(run.freq_swing_hz, (6.0 * 3.0 + 15.0) / 9.0);
        assert_eq!(run.mean_speed_mps, Some((1.0 + 1.5 + 0.6 + 1.4) / 4.0));
    }

    #[test]
    fn without_a_window_or_truth_those_parts_are_absent() {
        let mut s = RhythmStats::new(None, 0.5, [0.0, 6.0]);
        s.push(1.0, &rhythm([4.0; 4], [false; 4]), None, None);
        let r = s.report();
        assert_eq!(r.before_window, None);
        assert_eq!(r.in_window, None);
        let run = r.run.unwrap();
        assert_eq!(run.flight_share, None);
        assert_eq!(run.mean_speed_mps, None);
        assert_eq!(run.swing_share, 0.0);
        assert!(run.freq_swing_hz.is_nan());
        assert_eq!(RhythmStats::new(None, 0.5, [0.0, 6.0]).report().run, None);
    }
}
