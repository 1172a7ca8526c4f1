//! What the legs and the rhythm generator did, sample by sample, summed over one or more
//! stretches of a run: touchdowns (the footfall frequency), duty factor and flight, and the
//! RG's frequency overall, in stance and in swing, at its bounds, per touchdown, and its
//! agreement with the feet. One definition for eval's stride figure and gait verdict and for
//! deploy's rhythm report.
//!
//! A touchdown is a contact after at least [`TOUCHDOWN_AIR_MIN_S`] out of contact: a foot
//! that chatters (contact lost and regained within a few milliseconds) lands once.

use serde::{Deserialize, Serialize};

use crate::rhythm::{at_bound, is_stance};
use crate::robot::NUM_LEGS;

/// A contact counts as a touchdown after at least this long in the air (s).
pub const TOUCHDOWN_AIR_MIN_S: f64 = 0.03;

/// Running sums over samples `dt_s` apart. Call [`StrideSums::end_stretch`] between
/// episodes so that one episode's last swing does not join the next one's first.
#[derive(Clone, Copy, Debug)]
pub struct StrideSums {
    dt_s: f64,
    /// Samples in the air a landing needs to count ([`TOUCHDOWN_AIR_MIN_S`] rounded up).
    air_min: usize,
    /// The RG's frequency range (Hz), for the bound share.
    f_range_hz: [f32; 2],
    /// Samples each foot has been out of contact, up to the current one.
    air_run: [usize; NUM_LEGS],
    contact_samples: usize,
    /// Leg-samples in contact.
    down: usize,
    /// Samples with no foot in contact.
    flight: usize,
    touchdowns: usize,
    /// Leg-samples with an RG.
    rg: usize,
    rg_freq: f64,
    stance: usize,
    stance_freq: f64,
    swing_freq: f64,
    /// Leg-samples at a bound, per leg.
    bound: [usize; NUM_LEGS],
    /// RG cycles over all legs: Σ f·dt.
    cycles: f64,
    /// Leg-samples with both an RG and a contact state, and those where they agree.
    paired: usize,
    agree: usize,
}

/// What the sums come to (`None`: that input was never given).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrideMeasures {
    /// Touchdowns per second per leg, averaged over the legs (Hz).
    pub footfall_frequency_hz: Option<f64>,
    /// Share of leg-samples in contact.
    pub duty_factor: Option<f64>,
    /// Share of samples with no foot on the ground.
    pub flight_share: Option<f64>,
    /// Mean RG frequency over legs and samples (Hz).
    pub rg_frequency_hz: Option<f64>,
    /// Mean RG frequency of the legs in stance, φ ∈ [0, π) (Hz; NaN if none was).
    pub rg_frequency_stance_hz: Option<f64>,
    /// Mean RG frequency of the legs in swing, φ ∈ [π, 2π) (Hz; NaN if none was).
    pub rg_frequency_swing_hz: Option<f64>,
    /// Share of leg-samples in RG swing.
    pub swing_share: Option<f64>,
    /// Share of leg-samples whose RG frequency is at a bound of [f_min, f_max]
    /// (`rhythm::at_bound`: parked or pinned).
    pub rg_bound_share: Option<f64>,
    /// The largest of the legs' own bound shares (one leg's RG parked shows here).
    pub rg_bound_share_worst_leg: Option<f64>,
    /// Touchdowns per RG cycle (1 for a foot that lands once a cycle; NaN if the RG stood).
    pub touchdowns_per_rg_cycle: Option<f64>,
    /// Share of leg-samples where the foot's contact equals the RG's stance.
    pub rg_agreement: Option<f64>,
}

fn ratio(a: f64, b: usize) -> f64 {
    if b > 0 { a / b as f64 } else { f64::NAN }
}

impl StrideSums {
    /// Sums for samples `dt_s` apart and an RG map over `f_range_hz` = [f_min, f_max].
    pub fn new(dt_s: f64, f_range_hz: [f32; 2]) -> Self {
        StrideSums {
            dt_s,
            air_min: (TOUCHDOWN_AIR_MIN_S / dt_s - 1e-9).ceil().max(1.0) as usize,
            f_range_hz,
            air_run: [0; NUM_LEGS],
            contact_samples: 0,
            down: 0,
            flight: 0,
            touchdowns: 0,
            rg: 0,
            rg_freq: 0.0,
            stance: 0,
            stance_freq: 0.0,
            swing_freq: 0.0,
            bound: [0; NUM_LEGS],
            cycles: 0.0,
            paired: 0,
            agree: 0,
        }
    }

    /// Adds one sample: the feet's contacts (if known) and the RG's phases and frequencies
    /// (rad, Hz; if there is an RG).
    pub fn push(
        &mut self,
        contact: Option<&[bool; NUM_LEGS]>,
        rg: Option<(&[f32; NUM_LEGS], &[f32; NUM_LEGS])>,
    ) {
        if let Some(c) = contact {
            self.contact_samples += 1;
            self.flight += usize::from(c.iter().all(|d| !d));
            for (l, &down) in c.iter().enumerate() {
                if down {
                    self.down += 1;
                    self.touchdowns += usize::from(self.air_run[l] >= self.air_min);
                    self.air_run[l] = 0;
                } else {
                    self.air_run[l] += 1;
                }
            }
        }
        if let Some((phase, freq)) = rg {
            let [f_min, f_max] = self.f_range_hz;
            for l in 0..NUM_LEGS {
                let f = freq[l];
                let stance = is_stance(phase[l]);
                self.rg += 1;
                self.rg_freq += f as f64;
                self.cycles += f as f64 * self.dt_s;
                self.bound[l] += usize::from(at_bound(f, f_min, f_max));
                if stance {
                    self.stance += 1;
                    self.stance_freq += f as f64;
                } else {
                    self.swing_freq += f as f64;
                }
                if let Some(c) = contact {
                    self.paired += 1;
                    self.agree += usize::from(c[l] == stance);
                }
            }
        }
    }

    /// Ends a stretch (an episode): the next sample starts with every foot's air time at 0.
    pub fn end_stretch(&mut self) {
        self.air_run = [0; NUM_LEGS];
    }

    pub fn measures(&self) -> StrideMeasures {
        let feet = self.contact_samples > 0;
        let has_rg = self.rg > 0;
        let legs = self.contact_samples * NUM_LEGS;
        let span_s = self.contact_samples as f64 * self.dt_s;
        let swing = self.rg - self.stance;
        StrideMeasures {
            footfall_frequency_hz: feet.then(|| self.touchdowns as f64 / NUM_LEGS as f64 / span_s),
            duty_factor: feet.then(|| ratio(self.down as f64, legs)),
            flight_share: feet.then(|| ratio(self.flight as f64, self.contact_samples)),
            rg_frequency_hz: has_rg.then(|| ratio(self.rg_freq, self.rg)),
            rg_frequency_stance_hz: has_rg.then(|| ratio(self.stance_freq, self.stance)),
            rg_frequency_swing_hz: has_rg.then(|| ratio(self.swing_freq, swing)),
            swing_share: has_rg.then(|| ratio(swing as f64, self.rg)),
            rg_bound_share: has_rg.then(|| ratio(self.bound.iter().sum::<usize>() as f64, self.rg)),
            rg_bound_share_worst_leg: has_rg.then(|| {
                let worst = self.bound.iter().max().copied().unwrap_or(0);
                ratio(worst as f64, self.rg / NUM_LEGS)
            }),
            touchdowns_per_rg_cycle: (has_rg && feet).then(|| {
                if self.cycles > 1e-9 {
                    self.touchdowns as f64 / self.cycles
                } else {
                    f64::NAN
                }
            }),
            rg_agreement: (self.paired > 0).then(|| ratio(self.agree as f64, self.paired)),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::f32::consts::{PI, TAU};

    use super::*;

    /// `n` samples 10 ms apart of a trot whose RG runs at `f` Hz (from phase 0 for FR and RL,
    /// π for FL and RR) and whose feet follow the RG exactly.
    fn trot(sums: &mut StrideSums, f: f32, n: usize) {
        for k in 0..n {
            let base = (TAU * f * 0.01 * (k + 1) as f32).rem_euclid(TAU);
            let phase = [0.0, PI, PI, 0.0].map(|o: f32| (base + o).rem_euclid(TAU));
            let contact = phase.map(is_stance);
            sums.push(Some(&contact), Some((&phase, &[f; NUM_LEGS])));
        }
    }

    #[test]
    fn a_trot_that_follows_its_rg_lands_once_a_cycle() {
        let mut s = StrideSums::new(0.01, [0.0, 4.0]);
        // 2 Hz for 5 s: 10 cycles a leg, each leg lands once a cycle (by hand: 10 ± 1).
        trot(&mut s, 2.0, 500);
        let m = s.measures();
        let ff = m.footfall_frequency_hz.unwrap();
        assert!((ff - 2.0).abs() <= 0.2 + 1e-9, "{m:?}");
        assert!(
            (m.touchdowns_per_rg_cycle.unwrap() - 1.0).abs() <= 0.1,
            "{m:?}"
        );
        assert!((m.duty_factor.unwrap() - 0.5).abs() < 0.01, "{m:?}");
        assert_eq!(m.rg_agreement, Some(1.0));
        assert_eq!(m.rg_frequency_hz, Some(2.0));
        assert_eq!(m.rg_frequency_stance_hz, Some(2.0));
        assert_eq!(m.rg_bound_share, Some(0.0));
        assert!((m.swing_share.unwrap() - 0.5).abs() < 0.01, "{m:?}");
        // Two legs always down: never a flight phase.
        assert_eq!(m.flight_share, Some(0.0));
        // At the 4 Hz cap every leg-sample is at a bound.
        let mut pinned = StrideSums::new(0.01, [0.0, 4.0]);
        trot(&mut pinned, 4.0, 100);
        assert_eq!(pinned.measures().rg_bound_share, Some(1.0));
    }

    #[test]
    fn a_touchdown_needs_thirty_milliseconds_in_the_air() {
        let mut s = StrideSums::new(0.01, [0.0, 4.0]);
        let up = [false; NUM_LEGS];
        let down = [true; NUM_LEGS];
        // Down, 2 samples up (20 ms: chatter), down, 3 up (30 ms), down, 4 up, down.
        for c in [down, up, up, down, up, up, up, down, up, up, up, up, down] {
            s.push(Some(&c), None);
        }
        let m = s.measures();
        // Two touchdowns per leg in 13 samples (0.13 s).
        let want = 2.0 / 0.13;
        assert!(
            (m.footfall_frequency_hz.unwrap() - want).abs() < 1e-9,
            "{m:?}"
        );
        assert_eq!(m.rg_frequency_hz, None);
        assert_eq!(m.touchdowns_per_rg_cycle, None);
        assert!((m.flight_share.unwrap() - 9.0 / 13.0).abs() < 1e-12);
    }

    #[test]
    fn stretches_do_not_join_and_a_standing_rg_has_no_cycles() {
        let mut s = StrideSums::new(0.01, [0.0, 4.0]);
        let up = [false; NUM_LEGS];
        let down = [true; NUM_LEGS];
        for c in [up, up] {
            s.push(Some(&c), None);
        }
        s.end_stretch();
        // Two samples up before the break and two after: no 30 ms in the air.
        for c in [up, up, down] {
            s.push(Some(&c), None);
        }
        assert_eq!(s.measures().footfall_frequency_hz, Some(0.0));
        // An RG at 0 Hz: parked (at a bound), no cycles, so no touchdowns per cycle.
        let mut parked = StrideSums::new(0.01, [0.0, 4.0]);
        for _ in 0..10 {
            parked.push(Some(&down), Some((&[0.5; NUM_LEGS], &[0.0; NUM_LEGS])));
        }
        let m = parked.measures();
        assert_eq!(m.rg_bound_share, Some(1.0));
        assert_eq!(m.rg_bound_share_worst_leg, Some(1.0));
        assert!(m.touchdowns_per_rg_cycle.unwrap().is_nan());
        assert_eq!(m.rg_agreement, Some(1.0));
        assert!(m.rg_frequency_swing_hz.unwrap().is_nan());
        // One leg of four parked, the others at 2 Hz: a quarter overall, all of that leg.
        let mut one = StrideSums::new(0.01, [0.0, 4.0]);
        for _ in 0..10 {
            one.push(None, Some((&[0.5; NUM_LEGS], &[0.0, 2.0, 2.0, 2.0])));
        }
        let m = one.measures();
        assert_eq!(m.rg_bound_share, Some(0.25));
        assert_eq!(m.rg_bound_share_worst_leg, Some(1.0));
        // Without contacts: no footfalls, no agreement, no touchdowns per cycle.
        assert_eq!(m.footfall_frequency_hz, None);
        assert_eq!(m.rg_agreement, None);
        assert_eq!(m.touchdowns_per_rg_cycle, None);
    }

    #[test]
    fn a_foot_that_lands_twice_a_cycle_is_counted_twice() {
        // The RG at 2 Hz (a cycle is 50 samples), every foot up for 60 ms in each block of
        // 25 samples: 40 landings a leg in 10 s against 20 RG cycles (by hand).
        let mut s = StrideSums::new(0.01, [0.0, 4.0]);
        for t in 0..1000usize {
            let c = [!(6..12).contains(&(t % 25)); NUM_LEGS];
            let phase = [(TAU * 2.0 * 0.01 * t as f32).rem_euclid(TAU); NUM_LEGS];
            s.push(Some(&c), Some((&phase, &[2.0; NUM_LEGS])));
        }
        let m = s.measures();
        assert!(
            (m.touchdowns_per_rg_cycle.unwrap() - 2.0).abs() < 1e-6,
            "{m:?}"
        );
        assert!(
            (m.footfall_frequency_hz.unwrap() - 4.0).abs() < 1e-9,
            "{m:?}"
        );
        assert!((m.duty_factor.unwrap() - 19.0 / 25.0).abs() < 1e-9, "{m:?}");
    }
}
