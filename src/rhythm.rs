//! The rhythm generator (RG): one phase oscillator per leg whose frequency the policy sets
//! (paper Sec. III-D, Eq. 4). φ ∈ [0, π) is stance, [π, 2π) is swing.

use std::f32::consts::{PI, TAU};

use rand::Rng;

use crate::robot::NUM_LEGS;

/// The four legs' phases and current frequencies.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rhythm {
    /// φ per leg, in [0, 2π).
    pub phase: [f32; NUM_LEGS],
    /// f per leg (Hz), in [0, f_max].
    pub freq_hz: [f32; NUM_LEGS],
}

/// How an episode (or a deployment) starts the legs' phases. The paper does not say.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialPhases {
    /// Each leg's phase uniform in [0, 2π): no gait built in.
    #[default]
    Uniform,
    /// A trot: FR and RL at one phase uniform in [0, 2π), FL and RR half a cycle later.
    Trot,
}

impl InitialPhases {
    pub fn is_uniform(&self) -> bool {
        *self == InitialPhases::Uniform
    }
}

/// Legs of each trot pair (diagonals), in leg order FR, FL, RR, RL: FR–RL and FL–RR.
pub const TROT_HALF_CYCLE: [bool; NUM_LEGS] = [false, true, true, false];

/// φ ∈ [0, π) is stance.
#[inline]
pub fn is_stance(phase_rad: f32) -> bool {
    phase_rad < PI
}

/// Maps a raw policy output o to a frequency f = f_min + (f_max − f_min) · clip((o + 1) / 2,
/// 0, 1), so f ≥ f_min ≥ 0 always and legs can only move forward through their cycle. The
/// paper's map is f_min = 0 (f = f_max · clip(…)), which lets a policy stop a leg's RG; a
/// floor f_min > 0 keeps every RG turning. With f_min = 0 the result is bit-identical to
/// the paper's form (0 + x = x and f_max − 0 = f_max exactly).
#[inline]
pub fn freq_from_output(o: f32, f_min_hz: f32, f_max_hz: f32) -> f32 {
    f_min_hz + (f_max_hz - f_min_hz) * ((o + 1.0) * 0.5).clamp(0.0, 1.0)
}

/// An RG frequency within this share of the map's range from either end of [f_min, f_max]
/// counts as at a bound: parked near f_min or pinned near f_max, where the map's clip absorbs
/// the policy's output (and its exploration noise).
pub const BOUND_MARGIN: f32 = 0.02;

/// `f_hz` sits within [`BOUND_MARGIN`] of the range from f_min or f_max.
#[inline]
pub fn at_bound(f_hz: f32, f_min_hz: f32, f_max_hz: f32) -> bool {
    let margin = BOUND_MARGIN * (f_max_hz - f_min_hz);
    f_hz <= f_min_hz + margin || f_hz >= f_max_hz - margin
}

/// A raw policy output `o` maps to a frequency at a bound ([`at_bound`]) for any range:
/// clip((o + 1) / 2, 0, 1) within [`BOUND_MARGIN`] of 0 or 1.
#[inline]
pub fn output_at_bound(o: f32) -> bool {
    at_bound(((o + 1.0) * 0.5).clamp(0.0, 1.0), 0.0, 1.0)
}

impl Rhythm {
    /// The initial rhythm: phases as `kind` says, frequencies zero.
    pub fn initial(kind: InitialPhases, rng: &mut impl Rng) -> Self {
        match kind {
            InitialPhases::Uniform => Rhythm::random(rng),
            InitialPhases::Trot => {
                let base = rng.random_range(0.0..TAU);
                let mut r = Rhythm::default();
                for (p, later) in r.phase.iter_mut().zip(TROT_HALF_CYCLE) {
                    *p = if later {
                        (base + PI).rem_euclid(TAU)
                    } else {
                        base
                    };
                }
                r
            }
        }
    }

    /// Phases uniform in [0, 2π) per leg (no gait baked in), frequencies zero.
    pub fn random(rng: &mut impl Rng) -> Self {
        let mut r = Rhythm::default();
        for p in r.phase.iter_mut() {
            *p = rng.random_range(0.0..TAU);
        }
        r
    }

    /// Eq. 4: φ_t = (φ_{t−1} + 2π f T) mod 2π, with f from the policy's outputs `o`.
    /// `f_min_hz`, `f_max_hz`: the frequency map's range (`freq_from_output`).
    pub fn step(&mut self, o: &[f32; NUM_LEGS], f_min_hz: f32, f_max_hz: f32, dt_s: f32) {
        for ((phase, freq), &o) in self.phase.iter_mut().zip(&mut self.freq_hz).zip(o) {
            *freq = freq_from_output(o, f_min_hz, f_max_hz);
            let p = (*phase + TAU * *freq * dt_s).rem_euclid(TAU);
            // rem_euclid can round up to exactly 2π in f32.
            *phase = if p >= TAU { 0.0 } else { p };
        }
    }

    /// I_f: the RG says leg `i` is in stance (φ ∈ [0, π)).
    #[inline]
    pub fn stance(&self, i: usize) -> bool {
        is_stance(self.phase[i])
    }

    /// I_f for all legs.
    pub fn stance_all(&self) -> [bool; NUM_LEGS] {
        std::array::from_fn(|i| self.stance(i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn frequency_is_clipped_to_zero_and_f_max() {
        assert_eq!(freq_from_output(-3.0, 0.0, 4.0), 0.0);
        assert_eq!(freq_from_output(-1.0, 0.0, 4.0), 0.0);
        assert_eq!(freq_from_output(0.0, 0.0, 4.0), 2.0);
        assert_eq!(freq_from_output(1.0, 0.0, 4.0), 4.0);
        assert_eq!(freq_from_output(9.0, 0.0, 4.0), 4.0);
    }

    #[test]
    fn a_floor_maps_the_output_range_onto_f_min_to_f_max() {
        // f = 1 + 3·clip((o + 1)/2, 0, 1): o = −1 → 1, o = 0 → 2.5, o = 1 → 4 (by hand).
        assert_eq!(freq_from_output(-7.0, 1.0, 4.0), 1.0);
        assert_eq!(freq_from_output(-1.0, 1.0, 4.0), 1.0);
        assert_eq!(freq_from_output(0.0, 1.0, 4.0), 2.5);
        assert_eq!(freq_from_output(0.5, 1.0, 4.0), 3.25);
        assert_eq!(freq_from_output(1.0, 1.0, 4.0), 4.0);
        assert_eq!(freq_from_output(3.0, 1.0, 4.0), 4.0);
        // Without a floor the map is the paper's f_max · clip(…), bit for bit.
        for k in 0..=2000 {
            let o = -2.0 + k as f32 * 0.002;
            let paper = 4.0 * ((o + 1.0) * 0.5).clamp(0.0, 1.0);
            assert_eq!(
                freq_from_output(o, 0.0, 4.0).to_bits(),
                paper.to_bits(),
                "o = {o}"
            );
        }
    }

    #[test]
    fn the_bounds_are_the_last_two_percent_of_the_range_at_either_end() {
        // Range 1..4 Hz: 2 % is 0.06 Hz, so the bounds are [1, 1.06] and [3.94, 4] (by hand).
        assert!(at_bound(1.0, 1.0, 4.0));
        assert!(at_bound(1.059, 1.0, 4.0));
        assert!(!at_bound(1.07, 1.0, 4.0));
        assert!(!at_bound(3.93, 1.0, 4.0));
        assert!(at_bound(3.941, 1.0, 4.0));
        assert!(at_bound(4.0, 1.0, 4.0));
        // Outputs: o = 0.96 maps to 0.98 of the range, o = -0.96 to 0.02; beyond ±1 clipped.
        for o in [-5.0, -1.0, -0.961, 0.961, 1.0, 3.0] {
            assert!(output_at_bound(o), "o = {o}");
        }
        for o in [-0.95, 0.0, 0.5, 0.95] {
            assert!(!output_at_bound(o), "o = {o}");
        }
        // The same as mapping first, for the paper's 0..4 Hz map.
        for k in 0..=400 {
            let o = -2.0 + k as f32 * 0.01;
            let f = freq_from_output(o, 0.0, 4.0);
            assert_eq!(
                output_at_bound(o),
                at_bound(f, 0.0, 4.0),
                "o = {o}, f = {f}"
            );
        }
    }

    #[test]
    fn phase_advances_by_eq4_and_wraps_in_range() {
        let mut r = Rhythm {
            phase: [0.0, 3.0, 6.2, 1.0],
            freq_hz: [0.0; 4],
        };
        r.step(&[0.0, 1.0, 1.0, -1.0], 0.0, 4.0, 0.01);
        let d2 = TAU * 2.0 * 0.01;
        let d4 = TAU * 4.0 * 0.01;
        assert!((r.phase[0] - d2).abs() < 1e-6);
        assert!((r.phase[1] - (3.0 + d4)).abs() < 1e-6);
        assert!(
            (r.phase[2] - (6.2 + d4 - TAU)).abs() < 1e-5,
            "wrapped: {}",
            r.phase[2]
        );
        assert_eq!(r.phase[3], 1.0, "f = 0 holds the phase");
        assert_eq!(r.freq_hz, [2.0, 4.0, 4.0, 0.0]);
    }

    #[test]
    fn phase_stays_in_range_for_any_nonnegative_frequency() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut r = Rhythm::random(&mut rng);
        for k in 0..100_000 {
            let o: [f32; 4] = std::array::from_fn(|_| rng.random_range(-5.0..5.0));
            // Also enormous f_max and time steps: still in [0, 2π).
            let (f_max, dt) = if k % 7 == 0 { (1e6, 0.37) } else { (4.0, 0.01) };
            r.step(&o, 0.0, f_max, dt);
            for p in r.phase {
                assert!((0.0..TAU).contains(&p), "phase {p} out of [0, 2π)");
            }
        }
    }

    #[test]
    fn a_trot_start_puts_the_diagonals_together_half_a_cycle_apart() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut bases = Vec::new();
        for _ in 0..200 {
            let r = Rhythm::initial(InitialPhases::Trot, &mut rng);
            let [fr, fl, rr, rl] = r.phase;
            assert_eq!(fr, rl, "{r:?}");
            assert_eq!(fl, rr, "{r:?}");
            let apart = (fl - fr).rem_euclid(TAU);
            assert!((apart - PI).abs() < 1e-5, "{r:?}");
            assert!(r.phase.iter().all(|p| (0.0..TAU).contains(p)), "{r:?}");
            // Each diagonal pair in stance while the other swings.
            let s = r.stance_all();
            assert!(s[0] == s[3] && s[1] == s[2] && s[0] != s[1], "{r:?}");
            assert_eq!(r.freq_hz, [0.0; 4]);
            bases.push(fr);
        }
        // The pair's phase itself is spread over the cycle.
        let mean = bases.iter().sum::<f32>() / bases.len() as f32;
        assert!((mean - PI).abs() < 0.4, "mean phase {mean}");
        // Uniform: four independent phases (a trot only by chance).
        let u = Rhythm::initial(InitialPhases::Uniform, &mut rng);
        assert_ne!(u.phase[0], u.phase[3]);
    }

    #[test]
    fn stance_is_the_first_half_cycle() {
        let r = Rhythm {
            phase: [0.0, PI - 1e-4, PI, 6.0],
            freq_hz: [0.0; 4],
        };
        assert_eq!(r.stance_all(), [true, true, false, false]);
    }
}
