//! The files of a run's output folder (`rhyloc train --out DIR`), named once: the trainer
//! writes them, `train --continue`, `sweep` and `eval --run` / `--sweep` read them.

/// The run's latest checkpoint (policy, critic, Adam state, counters).
pub const LAST_CHECKPOINT: &str = "last.safetensors";
/// The policy of the latest checkpoint, as a policy file.
pub const POLICY_FILE: &str = "policy.safetensors";
/// The run's configuration as it was trained (overrides applied).
pub const CONFIG_FILE: &str = "config.toml";
/// Per-iteration training metrics.
pub const METRICS_FILE: &str = "metrics.csv";
/// The learning curve: tracking errors of the deterministic policy every few iterations.
pub const TRACKING_FILE: &str = "tracking.csv";
