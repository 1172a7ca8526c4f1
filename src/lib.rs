//! rhyloc: rhythmic quadruped locomotion (Sheng et al.) trained, evaluated and deployed
//! from one binary. Data flows one way:
//!
//! ```text
//! config ─► robot (URDF) ─► sim (rapier3d) ─► policy runtime ─► env ─► ppo ─► checkpoint
//!                                                                              │
//!                                           eval / deploy / export ◄─ policy ◄─┘
//! ```
//!
//! Module map (kept in sync with docs/code-map.md):
//! - [`config`]: configuration structs, docs/spec.md defaults, range checks, `base =`
//!   chains ([`config::chain`]);
//!   [`per_role`]: a value per joint role (ab/ad, hip, knee);
//!   [`schedule`]: what a config changes over a run (piecewise-linear curves)
//! - [`robot`]: the robot model, its URDF loader, the bundled robot
//! - [`sim`]: one robot in a rapier world (actuators, terrain, pushes, sensors, readouts)
//!   and parallel stepping of many worlds
//! - [`rhythm`], [`action`], [`reward`]: the rhythm generator, the four action modes, the
//!   15 reward terms; [`stride`]: touchdowns and the RG's use over a stretch of a run (eval's
//!   stride figure and gait verdict, deploy's rhythm report)
//! - [`runtime`]: the policy's runtime contract, observation and per-period state, shared
//!   by the training environment and deployment
//! - [`policy`]: the trained policy as a unit (normaliser, actor, runtime contract) and its
//!   files
//! - [`env`]: the paper's MDP (commands, noise, curriculum, randomisation, vec_env)
//! - [`nn`]: our MLP with backpropagation on faer, Adam, Gaussian head, normaliser
//! - [`ppo`]: rollouts, GAE, the PPO update, the trainer, checkpoints
//! - [`eval`]: evaluation protocols, tracking errors, falls, trot score, the paper's
//!   figures, gait verdicts, sweep tables
//! - [`deploy`]: `rhyloc deploy`: the loop over any driver, the mock robot, safety checks,
//!   Kalman estimator, MCAP log
//! - [`viz`]: what a viewer is shown (every link's frame, the robot's geometry, the ground,
//!   velocity arrows in Foxglove's schemas) and the MCAP recorder (deploy and eval logs)
//! - [`video`]: offscreen video of a robot (chase camera, software rasteriser, MP4 / GIF)
//! - [`export`]: the actor as ONNX with its runtime contract and parity vectors
//! - [`sweep`]: `rhyloc sweep`: many-seed / weight-noise job lines and a local runner
//! - [`scenario`]: scripted stand / trot / push / drop runs (`rhyloc sim`);
//!   [`robot_check`]: a profile's model and a 10 s stand (`rhyloc robot check`);
//!   [`robot_init`]: a profile written from a URDF (`rhyloc robot init`)
//! - [`bar`]: the bar a deployable policy has to pass (`eval --bar`, `bar_curve.csv`)
//! - [`bench`]: `rhyloc bench`; [`bench_walk`]: `rhyloc bench-walk`
//! - [`tensorboard`]: TensorBoard event files of a training run's curves
//! - [`error`], [`files`], [`report`], [`font`]: the error type, file reading and atomic
//!   writing, command reports as text or JSON, the embedded font; [`signals`]: SIGINT and
//!   SIGTERM as a stop at the next control step

pub mod action;
pub mod bar;
pub mod bench;
pub mod bench_walk;
pub mod bundled;
pub mod config;
pub mod deploy;
pub mod env;
pub mod error;
pub mod eval;
pub mod export;
pub mod files;
pub mod font;
pub mod fuzzing;
pub mod nn;
pub mod per_role;
pub mod plot;
pub mod policy;
pub mod ppo;
pub mod report;
pub mod reward;
pub mod rhythm;
pub mod robot;
pub mod robot_check;
pub mod robot_init;
pub mod run_dir;
pub mod runtime;
pub mod scenario;
pub mod schedule;
pub mod settings;
pub mod signals;
pub mod sim;
pub mod stride;
pub mod sweep;
pub mod tensorboard;
pub mod video;
pub mod viz;

pub use error::Error;

/// The bundled robot description, relative to the crate root.
pub const DEFAULT_URDF: &str = "assets/mini_cheetah.urdf";

/// Path of the bundled URDF: `assets/mini_cheetah.urdf` in the working directory if it
/// exists, otherwise the copy in the source tree this binary was built from.
pub fn default_urdf_path() -> std::path::PathBuf {
    let local = std::path::PathBuf::from(DEFAULT_URDF);
    if local.exists() {
        local
    } else {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_URDF)
    }
}
