//! One file per command: its flags (`Args`, clap) and its `run`, which parses what clap
//! cannot check, calls the library and prints the report.

pub mod bench;
pub mod bench_walk;
pub mod config;
pub mod deploy;
pub mod eval;
pub mod export;
pub mod log_recover;
pub mod robot_cmd;
pub mod sim;
pub mod sweep;
pub mod train;

use std::path::PathBuf;

use rhyloc::config::{Engine, SimConfig};
use rhyloc::{Error, robot};

/// `--robot` and `--urdf`, shared by every command that simulates the robot.
#[derive(clap::Args)]
pub struct RobotArg {
    /// Robot profile (TOML: URDF, standing pose, PD gains, limits; docs/robots.md)
    /// [default: assets/robots/mini_cheetah.toml, bundled]
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Robot description, instead of the profile's URDF [default: the profile's]
    #[arg(long)]
    pub urdf: Option<PathBuf>,
}

/// The default simulator configuration with the robot profile's gains and limits and the
/// command line's overrides, checked.
pub fn sim_config(
    engine: Engine,
    solver_iterations: usize,
    model: &robot::RobotModel,
) -> Result<SimConfig, Error> {
    let mut cfg = SimConfig {
        engine,
        solver_iterations,
        ..SimConfig::default()
    };
    cfg.apply_robot(&model.profile, model, &model.source)?;
    cfg.validate("command line")?;
    Ok(cfg)
}

/// The robot of `--robot` and `--urdf`, or the bundled one; inertias its profile balanced
/// are named on stderr.
pub fn load_robot(arg: &RobotArg) -> Result<robot::RobotModel, Error> {
    let model = robot::load(arg.robot.as_deref(), arg.urdf.as_deref())?;
    say_balanced(&model);
    Ok(model)
}

/// One stderr line per link inertia the profile's `balance_inertia` replaced.
fn say_balanced(model: &robot::RobotModel) {
    for b in &model.inertia_balanced {
        eprintln!("rhyloc: balance_inertia: {}", b.line());
    }
}

/// The robot to run `policy` on: `--robot` if given, else the profile the policy stores
/// (on `--urdf`, its bundled URDF or the URDF it was trained on); see
/// [`robot::load_for_policy`]. Compared with the model the policy was trained on: what
/// differs is printed on stderr and returned, and a change that needs permission is refused
/// without `--allow-model-change` ([`robot::compare::ModelCheck`]).
pub fn load_robot_for(
    arg: &RobotArg,
    policy: &rhyloc::policy::Policy,
    allow_model_change: bool,
) -> Result<(robot::RobotModel, Vec<robot::compare::ModelChange>), Error> {
    let trained = policy.spec.profile()?;
    let recorded = policy.spec.trained_model()?;
    let model = robot::load_for_policy(
        &trained,
        arg.robot.as_deref(),
        arg.urdf.as_deref(),
        recorded.as_ref(),
    )?;
    if let Some(why) = policy.spec.profile_mismatch(&model) {
        return Err(Error::invalid("robot", why));
    }
    say_balanced(&model);
    let Some(recorded) = recorded else {
        if let Some(why) = policy.spec.limits_mismatch(&model) {
            return Err(Error::invalid("urdf", why));
        }
        eprintln!(
            "rhyloc: the policy does not record the model it was trained on; only its joint \
             limits were compared with {}",
            model.source
        );
        return Ok((model, Vec::new()));
    };
    let check = robot::compare::ModelCheck::new(&recorded, &model)?;
    for line in check.lines() {
        eprintln!("rhyloc: model change: {line}");
    }
    if let Some(e) = check.refusal().filter(|_| !allow_model_change) {
        return Err(e);
    }
    let changes = check.changes;
    if changes.is_empty() && model.urdf_sha256 != recorded.urdf_sha256 {
        eprintln!(
            "rhyloc: {} is not the URDF the policy was trained on (SHA-256 {} against {}), but \
             its model is the same within the tolerances",
            model.source,
            &model.urdf_sha256[..12.min(model.urdf_sha256.len())],
            &recorded.urdf_sha256[..12.min(recorded.urdf_sha256.len())]
        );
    }
    Ok((model, changes))
}

/// A finite `value` of `flag` in [lo, hi] (`unit` follows the bounds in the message).
pub fn check_range(flag: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<(), Error> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::invalid(
            flag,
            format!("must be in [{lo}, {hi}]{unit}, got {value}"),
        ))
    }
}

/// The library names what a bad value is by its own field (`seeds`, `weight_noise`,
/// `state_source truth`), and a field its message mentions in backticks; this is the one
/// table from those names to the flags that set them. A name ending in a space is followed
/// by the value given.
const FLAG_OF_FIELD: &[(&str, &str)] = &[
    ("seeds", "--seeds"),
    ("allow_model_change", "--allow-model-change"),
    ("modes", "--modes"),
    ("terms", "--terms"),
    ("weight_noise", "--reward-weight-noise"),
    ("variants", "--variants"),
    ("out", "--out"),
    ("policy", "--policy"),
    ("robot", "--robot"),
    ("urdf", "--urdf"),
    ("plot", "--plot"),
    ("teleop", "--teleop"),
    ("live", "--live"),
    ("video", "--video"),
    ("sweep", "--sweep"),
    ("seconds", "--seconds"),
    ("push_newtons", "--push-newtons"),
    ("drop_height_m", "--drop-height"),
    ("no_rg_contacts", "--no-rg-contacts"),
    ("override ", "--set "),
    ("fault ", "--fault "),
    ("drag ", "--drag "),
    ("command ", "--command "),
    ("state_source ", "--estimator "),
];

/// `e` as the command line reports it: a library error about one of its fields names the
/// flag that set the field, and so does a field named in backticks in its message
/// ([`FLAG_OF_FIELD`]); every other error is unchanged.
pub fn with_flag_names(e: Error) -> Error {
    let Error::Invalid { what, mut msg } = e else {
        return e;
    };
    for (field, flag) in FLAG_OF_FIELD {
        msg = msg.replace(&format!("`{}`", field.trim_end()), flag.trim_end());
    }
    let renamed = FLAG_OF_FIELD
        .iter()
        .find_map(|(field, flag)| match field.strip_suffix(' ') {
            Some(_) => what
                .strip_prefix(field)
                .map(|value| format!("{flag}{value}")),
            None => (what == *field).then(|| flag.to_string()),
        });
    Error::invalid(renamed.unwrap_or(what), msg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn library_fields_become_flags_and_other_names_pass() {
        let shown = |what: &str| with_flag_names(Error::invalid(what, "m")).to_string();
        assert_eq!(shown("weight_noise"), "--reward-weight-noise: m");
        assert_eq!(shown("drag -20,0@5"), "--drag -20,0@5: m");
        assert_eq!(shown("state_source truth"), "--estimator truth: m");
        // Only a whole name, or a name and its value, is a field.
        assert_eq!(shown("policy config"), "policy config: m");
        assert_eq!(shown("dragging"), "dragging: m");
        assert_eq!(shown("driver"), "driver: m");
        let hint = Error::invalid("variants", "needs `weight_noise` above 0, not weight_noise");
        assert_eq!(
            with_flag_names(hint).to_string(),
            "--variants: needs --reward-weight-noise above 0, not weight_noise"
        );
        let io = Error::Config {
            file: "a.toml".into(),
            msg: "seeds".into(),
        };
        assert_eq!(with_flag_names(io).to_string(), "a.toml: seeds");
    }
}
