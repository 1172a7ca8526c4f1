//! The deploy loop's states and their transitions, after Cheetah-Software's control FSM
//! (passive, stand, locomotion) with its safety checker's latch:
//!
//! | state | motors | left by |
//! | --- | --- | --- |
//! | [`LoopState::Safe`] | PD hold of the standing pose q̂ | the first frame and IMU sample (→ running), a fault (→ damping) |
//! | [`LoopState::Running`] | the policy's PD targets | a fault or a non-finite action (→ damping) |
//! | [`LoopState::Damping`] | damping only (`kd` of the profile's `safe_mode_kd`) | the operator's re-arm (→ safe), else nothing: latched |
//! | [`LoopState::Stopped`] | none: the loop has returned | — |
//!
//! Every state goes to [`LoopState::Stopped`] when the run's duration ends or the operator
//! quits. A frame or IMU sample held for a few periods (stale, missing, dropped) is a
//! notice, not a state: the policy acts on the last good one until the checker gives up,
//! and giving up is a fault.

use serde::Serialize;

/// What the loop is doing with the motors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopState {
    /// No frame and IMU sample yet: hold the standing pose.
    Safe,
    /// The policy acts.
    Running,
    /// A fault was seen: damping only, until the end.
    Damping,
    /// The run is over.
    Stopped,
}

/// What happened in one control period, as far as the state is concerned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopEvent {
    /// A frame and an IMU sample are there to act on (fresh or held within the limits).
    Sensed,
    /// Nothing to act on yet.
    NotSensed,
    /// The checker found a fault, or the policy's action was not finite.
    Fault,
    /// The duration ended, or the operator quit.
    End,
    /// The operator re-armed the robot after a latched safe mode (`--rearm-after`).
    Rearm,
}

impl LoopState {
    /// The state after `event`.
    pub fn next(self, event: LoopEvent) -> LoopState {
        use LoopEvent as E;
        use LoopState as S;
        match (self, event) {
            (S::Stopped, _) | (_, E::End) => S::Stopped,
            (S::Damping, E::Rearm) => S::Safe,
            (S::Damping, _) | (_, E::Fault) => S::Damping,
            // Only a latched safe mode is re-armed.
            (s, E::Rearm) => s,
            (S::Safe, E::NotSensed) => S::Safe,
            (S::Safe | S::Running, E::Sensed) => S::Running,
            // Data that was there and is gone without a fault cannot happen: the checker
            // keeps the last good frame. Should it, the policy goes on with that frame.
            (S::Running, E::NotSensed) => S::Running,
        }
    }

    /// Whether the policy's targets reach the motors in this state.
    pub fn policy_acts(self) -> bool {
        self == LoopState::Running
    }

    /// Whether the state has latched the damping safe mode.
    pub fn is_damping(self) -> bool {
        self == LoopState::Damping
    }
}

#[cfg(test)]
mod tests {
    use super::{LoopEvent as E, LoopState as S};

    const STATES: [S; 4] = [S::Safe, S::Running, S::Damping, S::Stopped];
    const EVENTS: [E; 5] = [E::Sensed, E::NotSensed, E::Fault, E::End, E::Rearm];
    /// Every event but the operator's re-arm.
    const AUTOMATIC: [E; 4] = [E::Sensed, E::NotSensed, E::Fault, E::End];

    /// The whole transition table, written out by hand from the module's description.
    #[test]
    fn every_transition_of_the_table() {
        let table = [
            (
                S::Safe,
                [S::Running, S::Safe, S::Damping, S::Stopped, S::Safe],
            ),
            (
                S::Running,
                [S::Running, S::Running, S::Damping, S::Stopped, S::Running],
            ),
            (
                S::Damping,
                [S::Damping, S::Damping, S::Damping, S::Stopped, S::Safe],
            ),
            (
                S::Stopped,
                [S::Stopped, S::Stopped, S::Stopped, S::Stopped, S::Stopped],
            ),
        ];
        for (from, tos) in table {
            for (event, to) in EVENTS.iter().zip(tos) {
                assert_eq!(from.next(*event), to, "{from:?} on {event:?}");
                assert_eq!(to.policy_acts(), to == S::Running, "{to:?}");
            }
        }
    }

    /// Once a fault is seen, no sequence of later events but a re-arm gets the policy
    /// acting again.
    #[test]
    fn damping_latches_against_any_sequence_without_a_rearm() {
        // Every sequence of four events after a fault, from every state.
        for from in STATES {
            for code in 0..AUTOMATIC.len().pow(4) {
                let mut s = from.next(E::Fault);
                let mut c = code;
                for _ in 0..4 {
                    s = s.next(AUTOMATIC[c % AUTOMATIC.len()]);
                    c /= AUTOMATIC.len();
                    assert!(!s.policy_acts(), "{from:?} then fault then ... {s:?}");
                }
                assert!(
                    s == S::Damping || s == S::Stopped,
                    "{from:?}, code {code}: {s:?}"
                );
            }
        }
    }

    /// After a re-arm the loop holds the pose until it senses, then the policy acts.
    #[test]
    fn a_rearm_goes_through_the_safe_hold() {
        let s = S::Running.next(E::Fault).next(E::Rearm);
        assert_eq!(s, S::Safe);
        assert!(!s.policy_acts());
        assert_eq!(s.next(E::Sensed), S::Running);
    }
}
