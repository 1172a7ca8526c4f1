//! The fuzz targets' bodies, shared by `fuzz/` (cargo-fuzz, on nightly) and the regression
//! test `tests/fuzz_regressions.rs` (stable, every input kept under `tests/fuzz_inputs/`).
//!
//! Each takes arbitrary bytes, hands them to one of rhyloc's readers as a user's file or
//! argument would reach it, and must return, with a value or an error, without panicking.
//! Where a reader accepts the input, what a command does next with it runs too (a mesh's
//! hull, a policy's action), since that is where an accepted but odd input would break.

use std::path::{Path, PathBuf};

/// A fuzz target's body: arbitrary bytes in, a panic the only failure.
pub type Target = fn(&[u8]);

/// Every target, by the name of its `fuzz/fuzz_targets/NAME.rs` and its inputs' folder.
pub const TARGETS: [(&str, Target); 5] = [
    ("urdf", urdf),
    ("mesh", mesh),
    ("config", config),
    ("policy", policy),
    ("cli_values", cli_values),
];

/// A URDF as `--urdf` or a profile's `urdf` gives it (meshes refused: no folder), read as
/// is and with `balance_inertia`.
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for balance_inertia in [false, true] {
        let opts = crate::robot::urdf::Options {
            balance_inertia,
            ..Default::default()
        };
        let _ = crate::robot::urdf::parse_with(text, "fuzz.urdf", &opts);
    }
}

/// A collision mesh: the first byte picks STL or OBJ, the rest is the file; a mesh that
/// reads is then hulled, measured and decomposed as the loader would.
pub fn mesh(data: &[u8]) {
    let Some((&kind, bytes)) = data.split_first() else {
        return;
    };
    let ext = if kind % 2 == 0 { "stl" } else { "obj" };
    let Ok(tris) = crate::robot::mesh::read_bytes(bytes, ext, [1.0, 1.0, 1.0]) else {
        return;
    };
    let _ = crate::robot::mesh::volume_m3(&tris);
    let _ = crate::robot::mesh::bounds_m(&tris);
    if let Ok(hull) = crate::robot::mesh::hull(&tris) {
        let _ = hull.triangles();
    }
    if tris.len() <= MAX_DECOMPOSED_TRIANGLES {
        let _ = crate::robot::mesh::decompose(&tris, 2);
    }
}

/// Meshes larger than this are not decomposed in [`mesh`] (V-HACD's time grows with the
/// mesh; the fuzzer's inputs are small, this keeps each run quick).
const MAX_DECOMPOSED_TRIANGLES: usize = 64;

/// Files that `base =` chains of the [`config`] target name.
const CHAIN_FILES: [&str; 3] = ["a.toml", "b.toml", "c.toml"];

/// Configuration text: the first byte picks a training config, a robot profile, a `base =`
/// chain (the rest split at lines `---` into `a.toml`, `b.toml`, `c.toml`, `a.toml` asked
/// for) or a `--set` (its first line) applied to a config (the rest).
pub fn config(data: &[u8]) {
    let Some((&kind, bytes)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    match kind % 4 {
        0 => {
            let _ = crate::config::Config::parse(text, "fuzz.toml");
        }
        1 => {
            let _ = crate::robot::profile::RobotProfile::parse(text, "fuzz_robot.toml");
        }
        2 => {
            let files: Vec<(PathBuf, String)> = text
                .split("\n---\n")
                .zip(CHAIN_FILES)
                .map(|(t, name)| (PathBuf::from(name), t.to_string()))
                .collect();
            // The chain hands the reader its normalised paths (`./b.toml` is `b.toml`).
            let read = |p: &Path| {
                files
                    .iter()
                    .find(|(name, _)| name == p)
                    .map(|(_, t)| t.clone())
                    .ok_or_else(|| {
                        crate::Error::invalid("fuzz", format!("{}: no such file", p.display()))
                    })
            };
            let Ok(chain) = crate::config::chain::Chain::resolve::<crate::config::Config>(
                Path::new(CHAIN_FILES[0]),
                &read,
            ) else {
                return;
            };
            let _ = crate::config::Config::resolve(&chain, &[]);
        }
        _ => {
            let (set, rest) = text.split_once('\n').unwrap_or((text, ""));
            let _ = crate::config::Config::parse_with_overrides(rest, "fuzz.toml", &[set.into()]);
        }
    }
}

/// A policy or checkpoint file as `--policy`, `--checkpoint` or `--resume` reads it; a
/// policy that reads acts once on a zero observation.
pub fn policy(data: &[u8]) {
    if let Ok(p) = crate::policy::Policy::from_bytes(data, "fuzz.safetensors") {
        let mut scratch = Default::default();
        let _ = p.act(&vec![0.0; p.obs_dim()], &mut scratch);
    }
    let _ = crate::ppo::checkpoint::Checkpoint::from_bytes(data, "fuzz.safetensors");
}

/// Command-line values: the text as `--command`, `--drag` and `--fault`, and as a
/// `--schedule` file.
pub fn cli_values(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = crate::deploy::parse::parse_command(text);
    let _ = crate::deploy::parse::parse_drag(text);
    let _ = crate::deploy::parse::parse_fault(text);
    if let Ok(schedule) = crate::deploy::parse::parse_schedule(text, "fuzz_schedule.txt") {
        for t in [0.0, 1.0, 1e9] {
            let _ = crate::deploy::parse::command_at(&schedule, t);
        }
    }
}
