//! PPO as the paper configures it (docs/spec.md §5): networks, rollout storage with GAE,
//! collection from any vectorised environment, the update.

pub mod actor_critic;
pub mod checkpoint;
pub mod collect;
pub mod rg_outputs;
pub mod rollout;
pub mod tracking;
pub mod trainer;
pub mod update;

pub use actor_critic::ActorCritic;
pub use collect::{Environment, Transition, collect};
pub use rollout::Rollout;
pub use update::{PpoConfig, UpdateStats, update};
