//! A policy's runtime contract and state, shared by the training environment and the deploy
//! loop (it sits below both, so the environment does not reach up into [`crate::policy`]):
//!
//! - [`spec`]: the contract stored with every policy (action layout, RG map, limits, gains,
//!   periods, latency);
//! - [`obs`]: the observation layout and its assembly;
//! - [`PolicyRuntime`] (this file): the state a running policy carries between control
//!   periods and the two things it does each period:
//!
//! 1. [`PolicyRuntime::observe`]: command, sensed (or estimated) state, q̂ and the rhythm
//!    → the observation;
//! 2. [`PolicyRuntime::apply`]: the action → the rhythm steps first (Eq. 4), then the joint
//!    targets (Eqs. 2–3, clamped to the joint limits).
//!
//! Initial state ([`PolicyRuntime::new`]): q̂ = q_ref, RG frequencies 0, the phases as the
//! policy's `rg_initial_phases` says (by default each leg's uniform in [0, 2π), no gait
//! baked in; or a trot); without an RG the phases stay 0.

pub mod obs;
pub mod spec;

use rand::Rng;

use crate::rhythm::Rhythm;
use crate::robot::NUM_JOINTS;
use obs::ObsState;
use spec::RuntimeSpec;

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PolicyRuntime {
    rhythm: Rhythm,
    /// q̂: the joint targets (rad) of the last period.
    q_hat: [f32; NUM_JOINTS],
}

impl PolicyRuntime {
    /// The initial state, phases drawn from `rng` in the RG modes.
    pub fn new(spec: &RuntimeSpec, rng: &mut impl Rng) -> Self {
        let mut r = PolicyRuntime::from_state(Rhythm::default(), spec.joints.q_ref);
        r.reset(spec, rng);
        r
    }

    /// A runtime in a given state (a test, or a driver resuming).
    pub fn from_state(rhythm: Rhythm, q_hat: [f32; NUM_JOINTS]) -> Self {
        PolicyRuntime { rhythm, q_hat }
    }

    /// Back to the initial state.
    pub fn reset(&mut self, spec: &RuntimeSpec, rng: &mut impl Rng) {
        self.q_hat = spec.joints.q_ref;
        self.rhythm = if spec.mode().has_rg() {
            Rhythm::initial(spec.rg_initial_phases, rng)
        } else {
            Rhythm::default()
        };
    }

    pub fn rhythm(&self) -> &Rhythm {
        &self.rhythm
    }

    pub fn q_hat(&self) -> &[f32; NUM_JOINTS] {
        &self.q_hat
    }

    /// Writes the observation (length `spec.obs_dim()`) for `command` (v̂x, v̂y in m/s,
    /// ω̂z in rad/s) and the sensed state `s`.
    pub fn observe(&self, spec: &RuntimeSpec, command: &[f32; 3], s: &ObsState, out: &mut [f32]) {
        obs::build(spec.mode(), command, s, &self.q_hat, &self.rhythm, out);
    }

    /// Applies one action: steps the rhythm, then the joint targets; returns q̂ (rad).
    pub fn apply(&mut self, spec: &RuntimeSpec, action: &[f32]) -> &[f32; NUM_JOINTS] {
        let (rg_out, joint_out) = spec.mode().split(action);
        if spec.mode().has_rg() {
            self.rhythm.step(
                &rg_out,
                spec.rg_f_min_hz,
                spec.rg_f_max_hz,
                spec.policy_dt_s as f32,
            );
        }
        self.q_hat = spec.joints.targets(&joint_out, &self.q_hat);
        &self.q_hat
    }
}
