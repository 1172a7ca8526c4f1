//! The gait verdict of the paper's Fig. 3: success, or Failure I (a leg dragging: it never
//! clears the ground) or Failure II (a leg hanging: it never touches down), from each leg's
//! duty factor and swing clearance over an episode; `no_gait` (not one of the paper's
//! categories) for a robot that falls, stands, or steps without going anywhere; and which
//! footfall pattern the legs keep (trot, pace, bound), from how their contacts line up in
//! pairs. With the rhythm judged too ([`GaitReport::with_rhythm`]), a walking robot whose
//! RG sits at a bound is `rg_unused` and one whose feet land too often is `vibrating`.

use serde::{Deserialize, Serialize};

use crate::robot::{LEG_NAMES, NUM_LEGS};
use crate::stride::StrideMeasures;

/// A leg whose foot never rises above this (m) while out of contact is dragging (the
/// reward's foot-clearance threshold).
pub const CLEARANCE_MIN_M: f32 = 0.01;
/// A leg in contact at least this share of the time never lifts: dragging.
pub const DUTY_DRAGGING: f64 = 0.97;
/// A leg in contact at most this share of the time never touches down: hanging.
pub const DUTY_HANGING: f64 = 0.03;
/// A footfall pattern is named when its pairs' contacts agree at least this share of the
/// time (and more than the other kinds of pair do).
pub const PATTERN_AGREEMENT_MIN: f64 = 0.75;
/// A robot whose mean forward speed stays under this share of the commanded speed does not
/// walk (`no_gait`), however its legs move.
pub const NO_GAIT_PROGRESS_MIN: f64 = 0.1;
/// A leg's RG at a bound of its map (parked or pinned) at least this share of the time is
/// not used as a rhythm generator (`rg_unused`).
pub const RG_UNUSED_BOUND_SHARE: f64 = 0.9;
/// More touchdowns than this per RG cycle: the feet vibrate on the RG's rhythm.
pub const VIBRATING_TOUCHDOWNS_PER_RG_CYCLE: f64 = 1.5;
/// More touchdowns than this per second per leg (Hz), in any mode: the feet vibrate.
pub const VIBRATING_FOOTFALL_HZ: f64 = 8.0;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegGait {
    pub leg: &'static str,
    /// Share of the time in contact.
    pub duty_factor: f64,
    /// Highest foot height above the ground while out of contact (m); 0 if never out.
    pub swing_clearance_m: f64,
    pub touchdowns: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Success,
    FailureDragging,
    FailureHanging,
    /// The robot fell, stood (no leg lifts), or stepped without moving: not a gait at all.
    /// The paper has no such category; it is counted apart from its two failures.
    NoGait,
    /// It walks, but a leg's RG sits at a bound of its map (parked at f_min or pinned at
    /// f_max) at least [`RG_UNUSED_BOUND_SHARE`] of the time: a clock or a brake, not a
    /// rhythm generator. Not one of the paper's categories.
    RgUnused,
    /// It walks, but the feet land more than [`VIBRATING_TOUCHDOWNS_PER_RG_CYCLE`] times
    /// per RG cycle, or more than [`VIBRATING_FOOTFALL_HZ`] times a second per leg. Not one
    /// of the paper's categories.
    Vibrating,
}

impl Verdict {
    /// Every verdict, in the order of the sweep table's columns.
    pub const ALL: [Verdict; 6] = [
        Verdict::Success,
        Verdict::FailureDragging,
        Verdict::FailureHanging,
        Verdict::NoGait,
        Verdict::RgUnused,
        Verdict::Vibrating,
    ];

    /// The verdict as written in gait.json, gait.csv and sweep tables (its serde spelling).
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Success => "success",
            Verdict::FailureDragging => "failure_dragging",
            Verdict::FailureHanging => "failure_hanging",
            Verdict::NoGait => "no_gait",
            Verdict::RgUnused => "rg_unused",
            Verdict::Vibrating => "vibrating",
        }
    }
}

/// The share of the time both legs of a pair are in the same state (both down or both
/// up), averaged over the two pairs of each kind.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairAgreement {
    /// FR–FL and RR–RL: together in a bound (or a pronk).
    pub lateral: f64,
    /// FR–RL and FL–RR: together in a trot.
    pub diagonal: f64,
    /// FR–RR and FL–RL: together in a pace.
    pub same_side: f64,
}

impl PairAgreement {
    /// Legs: 0 FR, 1 FL, 2 RR, 3 RL.
    pub fn of(contacts: &[[bool; NUM_LEGS]]) -> Self {
        let n = contacts.len().max(1) as f64;
        let agree =
            |a: usize, b: usize| contacts.iter().filter(|c| c[a] == c[b]).count() as f64 / n;
        PairAgreement {
            lateral: 0.5 * (agree(0, 1) + agree(2, 3)),
            diagonal: 0.5 * (agree(0, 3) + agree(1, 2)),
            same_side: 0.5 * (agree(0, 2) + agree(1, 3)),
        }
    }

    /// Diagonal agreement less lateral agreement, clipped to [0, 1]: 1 for a perfect trot
    /// (diagonals together, left and right apart), 0 for standing, pronking, pacing or
    /// bounding. The bar's trot score.
    pub fn trot_score(&self) -> f64 {
        (self.diagonal - self.lateral).clamp(0.0, 1.0)
    }

    /// [`Pattern::Trot`], [`Pattern::Pace`] or [`Pattern::Bound`] when one kind of pair
    /// agrees at least [`PATTERN_AGREEMENT_MIN`] of the time and more than the others;
    /// [`Pattern::PronkOrStand`] when all do; otherwise [`Pattern::Mixed`].
    pub fn pattern(&self) -> Pattern {
        let kinds = [
            (self.diagonal, Pattern::Trot),
            (self.same_side, Pattern::Pace),
            (self.lateral, Pattern::Bound),
        ];
        let high: Vec<Pattern> = kinds
            .iter()
            .filter(|(a, _)| *a >= PATTERN_AGREEMENT_MIN)
            .map(|(_, p)| *p)
            .collect();
        match high.as_slice() {
            [one] => *one,
            [_, _, _] => Pattern::PronkOrStand,
            _ => Pattern::Mixed,
        }
    }
}

/// The footfall pattern the legs keep, read from their pairs' agreement
/// ([`PairAgreement::pattern`]); on disk as `trot`, `pace`, `bound`, `pronk or stand`,
/// `mixed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Pattern {
    /// Diagonal pairs together.
    #[serde(rename = "trot")]
    Trot,
    /// Same-side pairs together.
    #[serde(rename = "pace")]
    Pace,
    /// Fore pair and hind pair together.
    #[serde(rename = "bound")]
    Bound,
    /// Every kind of pair together: all four feet down (or up) at once.
    #[serde(rename = "pronk or stand")]
    PronkOrStand,
    /// No kind of pair together often enough.
    #[serde(rename = "mixed")]
    Mixed,
}

impl Pattern {
    /// Every pattern.
    pub const ALL: [Pattern; 5] = [
        Pattern::Trot,
        Pattern::Pace,
        Pattern::Bound,
        Pattern::PronkOrStand,
        Pattern::Mixed,
    ];

    /// The pattern as written in stride.csv, gait reports and sweep tables (its serde
    /// spelling).
    pub fn name(self) -> &'static str {
        match self {
            Pattern::Trot => "trot",
            Pattern::Pace => "pace",
            Pattern::Bound => "bound",
            Pattern::PronkOrStand => "pronk or stand",
            Pattern::Mixed => "mixed",
        }
    }
}

impl std::fmt::Display for Pattern {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GaitReport {
    pub verdict: Verdict,
    /// The leg that failed, if one did.
    pub leg: Option<&'static str>,
    pub legs: Vec<LegGait>,
    pub pairs: PairAgreement,
    /// [`PairAgreement::pattern`] of `pairs`.
    pub pattern: Pattern,
    /// [`PairAgreement::trot_score`] of `pairs`.
    pub trot_score: f64,
    /// What the base did (the `no_gait` checks).
    pub motion: Motion,
    /// Footfalls and the RG's use over the episode, when [`GaitReport::with_rhythm`]
    /// judged them.
    pub rhythm: Option<StrideMeasures>,
}

impl GaitReport {
    /// The verdict once the rhythm is judged too: a `success` becomes `rg_unused` if a
    /// leg's RG sat at a bound at least [`RG_UNUSED_BOUND_SHARE`] of the time, else
    /// `vibrating` if the feet landed more than [`VIBRATING_TOUCHDOWNS_PER_RG_CYCLE`]
    /// times per RG cycle or more than [`VIBRATING_FOOTFALL_HZ`] times a second per leg.
    /// The other verdicts stand (the paper's failures and `no_gait` come first).
    pub fn with_rhythm(mut self, m: &StrideMeasures) -> Self {
        let unused = m
            .rg_bound_share_worst_leg
            .is_some_and(|b| b >= RG_UNUSED_BOUND_SHARE);
        let vibrating = m
            .touchdowns_per_rg_cycle
            .is_some_and(|t| t > VIBRATING_TOUCHDOWNS_PER_RG_CYCLE)
            || m.footfall_frequency_hz
                .is_some_and(|f| f > VIBRATING_FOOTFALL_HZ);
        if self.verdict == Verdict::Success {
            if unused {
                self.verdict = Verdict::RgUnused;
            } else if vibrating {
                self.verdict = Verdict::Vibrating;
            }
        }
        self.rhythm = Some(*m);
        self
    }
}

/// What the base did over the classified episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Motion {
    /// The robot fell before the episode's end.
    pub fell: bool,
    /// Mean forward speed of the base over the episode (body frame, m/s).
    pub mean_vx_mps: f64,
    /// The commanded forward speed (m/s).
    pub command_vx_mps: f64,
}

/// Classifies per-step contacts and foot heights (m) of one episode and what the base did:
/// `no_gait` if it fell or no leg ever lifts (it stands); else Failure II if a leg never
/// touches down, Failure I if a leg never lifts; else `no_gait` if the base covered less
/// than [`NO_GAIT_PROGRESS_MIN`] of the commanded speed (stepping in place); else success.
pub fn classify(
    contacts: &[[bool; NUM_LEGS]],
    foot_height_m: &[[f32; NUM_LEGS]],
    motion: &Motion,
) -> GaitReport {
    assert_eq!(
        contacts.len(),
        foot_height_m.len(),
        "one height per contact sample"
    );
    let n = contacts.len().max(1) as f64;
    let legs: Vec<LegGait> = (0..NUM_LEGS)
        .map(|l| {
            let down = contacts.iter().filter(|c| c[l]).count();
            let clearance = contacts
                .iter()
                .zip(foot_height_m)
                .filter(|(c, _)| !c[l])
                .map(|(_, h)| h[l])
                .fold(0.0f32, f32::max);
            let touchdowns = contacts.windows(2).filter(|w| !w[0][l] && w[1][l]).count();
            LegGait {
                leg: LEG_NAMES[l],
                duty_factor: down as f64 / n,
                swing_clearance_m: clearance as f64,
                touchdowns,
            }
        })
        .collect();
    let drags = |g: &LegGait| {
        g.duty_factor >= DUTY_DRAGGING || g.swing_clearance_m < CLEARANCE_MIN_M as f64
    };
    let hanging = legs.iter().find(|g| g.duty_factor <= DUTY_HANGING);
    let dragging = legs.iter().find(|g| drags(g));
    let stands = legs.iter().all(drags);
    let stalls = motion.command_vx_mps > 0.0
        && motion.mean_vx_mps < NO_GAIT_PROGRESS_MIN * motion.command_vx_mps;
    let (verdict, leg) = match (hanging, dragging) {
        _ if motion.fell || stands => (Verdict::NoGait, None),
        (Some(g), _) => (Verdict::FailureHanging, Some(g.leg)),
        (None, Some(g)) => (Verdict::FailureDragging, Some(g.leg)),
        (None, None) if stalls => (Verdict::NoGait, None),
        (None, None) => (Verdict::Success, None),
    };
    let pairs = PairAgreement::of(contacts);
    GaitReport {
        verdict,
        leg,
        legs,
        pairs,
        pattern: pairs.pattern(),
        trot_score: pairs.trot_score(),
        motion: *motion,
        rhythm: None,
    }
}

/// How well a leg stands: how fast its foot slides while in contact, and how often the
/// simulator's contact agrees with the RG's stance (what the deploy estimator assumes).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegStance {
    pub leg: &'static str,
    /// Mean horizontal foot speed while in contact (m/s); 0 if never in contact.
    pub slip_mps: f64,
    /// Share of the time contact equals RG stance (φ ∈ [0, π)); `None` without an RG.
    pub rg_agreement: Option<f64>,
}

/// Per-leg stance quality from per-step contacts, foot speeds (m/s) and RG phases (rad;
/// empty without an RG).
pub fn stance_quality(
    contacts: &[[bool; NUM_LEGS]],
    foot_speed_xy_mps: &[[f32; NUM_LEGS]],
    rg_phase: &[[f32; NUM_LEGS]],
) -> Vec<LegStance> {
    let n = contacts.len().max(1) as f64;
    (0..NUM_LEGS)
        .map(|l| {
            let (sum, down) = contacts
                .iter()
                .zip(foot_speed_xy_mps)
                .filter(|(c, _)| c[l])
                .fold((0.0f64, 0usize), |(s, k), (_, v)| (s + v[l] as f64, k + 1));
            let rg_agreement =
                (rg_phase.len() == contacts.len() && !rg_phase.is_empty()).then(|| {
                    contacts
                        .iter()
                        .zip(rg_phase)
                        .filter(|(c, ph)| c[l] == crate::rhythm::is_stance(ph[l]))
                        .count() as f64
                        / n
                });
            LegStance {
                leg: LEG_NAMES[l],
                slip_mps: if down > 0 { sum / down as f64 } else { 0.0 },
                rg_agreement,
            }
        })
        .collect()
}
