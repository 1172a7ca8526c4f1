//! The `rhyloc` binary: output formats and one-line errors with a non-zero exit.

use std::process::Command;

#[path = "common/cli.rs"]
mod run;
use run::{fails, rhyloc, succeeds};

/// Trains configs/quick.toml for `iterations` into a fresh `dir`.
fn train_quick(dir: &std::path::Path, iterations: &str) {
    std::fs::remove_dir_all(dir).ok();
    succeeds(&[
        "train",
        "--config",
        "configs/quick.toml",
        "--iterations",
        iterations,
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ]);
}

fn as_str(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn fails_with(args: &[&str], needle: &str) {
    let err = fails(args);
    assert!(err.contains(needle), "{args:?}: {err}");
}

#[test]
fn sim_json_has_every_field() {
    let out = succeeds(&["sim", "--seconds", "0.5", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "fell",
        "base_height_final_m",
        "base_height_min_m",
        "max_tilt_rad",
        "sim_seconds",
        "physics_steps_per_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["fell"], false);
    assert!((v["sim_seconds"].as_f64().unwrap() - 0.5).abs() < 1e-3);
}

#[test]
fn sim_text_output_is_readable() {
    let out = rhyloc(&["sim", "--gait", "trot", "--seconds", "0.2"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.lines()
            .any(|l| l.starts_with("fell") && l.ends_with("false")),
        "{text}"
    );
}

#[test]
fn negative_seconds_is_refused() {
    fails_with(
        &["sim", "--seconds", "-1"],
        "--seconds: must be in (0, 3600], got -1",
    );
}

#[test]
fn a_negative_drop_is_refused() {
    fails_with(
        &["sim", "--drop-height", "-0.1"],
        "--drop-height: must be in [0, 5] m, got -0.1",
    );
}

#[test]
fn a_missing_urdf_is_named() {
    fails_with(
        &["sim", "--urdf", "no/such.urdf"],
        "no/such.urdf: cannot read URDF",
    );
}

#[test]
fn a_urdf_missing_a_leg_joint_is_named() {
    let text = include_str!("../assets/mini_cheetah.urdf").replace(
        r#"<joint name="RR_hip_joint" type="revolute">"#,
        r#"<joint name="RR_hip_joint" type="fixed">"#,
    );
    let path = std::env::temp_dir().join(format!("rhyloc-cli-{}.urdf", std::process::id()));
    std::fs::write(&path, text).unwrap();
    fails_with(
        &["sim", "--urdf", path.to_str().unwrap()],
        "leg starting at joint 'RR_abad_joint': the chain ends at link 'RR_shank' after 2 \
         revolute joint(s) (0 movable joints below it; fixed joints merged on the way: \
         [\"RR_hip_joint\", \"RR_foot_fixed\"]); expected 3",
    );
    std::fs::remove_file(path).ok();
}

#[test]
fn an_unknown_terrain_is_refused() {
    fails_with(
        &["sim", "--terrain", "moon"],
        "terrain: unknown variant `moon`, expected `flat` or `hills`",
    );
}

/// tensorflow.Event and Summary as event.proto declares them (written here, not taken
/// from rhyloc, so that the test reads the file as any reader of the format would).
#[derive(Clone, PartialEq, prost::Message)]
struct TbEvent {
    #[prost(double, tag = "1")]
    wall_time: f64,
    #[prost(int64, tag = "2")]
    step: i64,
    #[prost(string, optional, tag = "3")]
    file_version: Option<String>,
    #[prost(message, optional, tag = "5")]
    summary: Option<TbSummary>,
}

#[derive(Clone, PartialEq, prost::Message)]
struct TbSummary {
    #[prost(message, repeated, tag = "1")]
    value: Vec<TbValue>,
}

#[derive(Clone, PartialEq, prost::Message)]
struct TbValue {
    #[prost(string, tag = "1")]
    tag: String,
    #[prost(float, optional, tag = "2")]
    simple_value: Option<f32>,
}

/// CRC-32C by the table-free definition, masked as TFRecord masks it.
fn tfrecord_masked_crc(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = (crc >> 1) ^ (0x82F6_3B78 & (crc & 1).wrapping_neg());
        }
    }
    (!crc).rotate_right(15).wrapping_add(0xa282_ead8)
}

/// Every event of the one `events.out.tfevents.*` file in `dir`, each record's two CRCs
/// checked.
fn tensorboard_events(dir: &std::path::Path) -> Vec<TbEvent> {
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("events.out.tfevents.")
        })
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let bytes = std::fs::read(&files[0]).unwrap();
    let mut at = 0;
    let mut out = Vec::new();
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
    while at < bytes.len() {
        let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        assert_eq!(
            u32_at(at + 8),
            tfrecord_masked_crc(&bytes[at..at + 8]),
            "length CRC"
        );
        let data = &bytes[at + 12..at + 12 + len];
        assert_eq!(u32_at(at + 12 + len), tfrecord_masked_crc(data), "data CRC");
        out.push(<TbEvent as prost::Message>::decode(data).unwrap());
        at += 16 + len;
    }
    out
}

/// Checks that `dir`'s TensorBoard events hold its metrics.csv (`header` its text): one
/// event per iteration with every column but the step, and the tracking figures at the
/// checkpoint (iteration 3).
fn tensorboard_matches_metrics(dir: &std::path::Path, header: &str) {
    let events = tensorboard_events(dir);
    assert_eq!(events[0].file_version.as_deref(), Some("brain.Event:2"));
    let steps: Vec<i64> = events[1..].iter().map(|e| e.step).collect();
    assert_eq!(steps, [1, 2, 3]);
    let scalar = |e: &TbEvent, tag: &str| {
        let v = e
            .summary
            .as_ref()
            .unwrap()
            .value
            .iter()
            .find(|v| v.tag == tag);
        v.unwrap_or_else(|| panic!("no {tag}"))
            .simple_value
            .unwrap() as f64
    };
    let k_c = metrics_column(dir, "k_c");
    let reward = metrics_column(dir, "reward_rg_phase");
    for (k, e) in events[1..].iter().enumerate() {
        assert!((scalar(e, "ppo/k_c") - k_c[k]).abs() <= 1e-6 * k_c[k]);
        assert!((scalar(e, "reward/reward_rg_phase") - reward[k]).abs() <= 1e-6);
        let n = e.summary.as_ref().unwrap().value.len();
        let columns = header.lines().next().unwrap().split(',').count();
        assert_eq!(
            n,
            columns - 1 + if k == 2 { 3 } else { 0 },
            "every column but the step"
        );
    }
    let tracking = std::fs::read_to_string(dir.join("tracking.csv")).unwrap();
    let e_vx: f64 = tracking
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(3)
        .unwrap()
        .parse()
        .unwrap();
    assert!((scalar(&events[3], "tracking/e_vx") - e_vx).abs() < 1e-5);
}

/// Every row of `d`'s metrics.csv without its timing columns.
fn learning_columns(d: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(d.join("metrics.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let timing = [
        "wall_s",
        "samples_per_s",
        "collect_s",
        "update_s",
        "collect_env_steps_per_s",
    ];
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .zip(&header)
                .filter(|(_, h)| !timing.contains(h))
                .map(|(v, _)| v.to_string())
                .collect()
        })
        .collect()
}

/// The last row of `d`'s tracking.csv without its wall time.
fn last_tracking_row(d: &std::path::Path) -> Vec<String> {
    let t = std::fs::read_to_string(d.join("tracking.csv")).unwrap();
    let last: Vec<String> = t
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    vec![
        last[0].clone(),
        last[1].clone(),
        last[3].clone(),
        last[4].clone(),
        last[5].clone(),
    ]
}

#[test]
fn train_quick_writes_metrics_tracking_and_a_checkpoint_then_resumes() {
    let dir = std::env::temp_dir().join(format!("rhyloc-train-{}", std::process::id()));
    train_quick(&dir, "3");
    let d = dir.to_str().unwrap();
    let rows = |f: &str| {
        std::fs::read_to_string(dir.join(f))
            .unwrap()
            .lines()
            .count()
            - 1
    };
    assert_eq!(rows("metrics.csv"), 3);
    assert_eq!(rows("tracking.csv"), 1);
    assert!(dir.join("checkpoints/iter_000003.safetensors").exists());
    // The run's policy file is the latest checkpoint's policy.
    let policy = rhyloc::policy::Policy::load(&dir.join("policy.safetensors")).unwrap();
    let last = rhyloc::ppo::checkpoint::Checkpoint::load(&dir.join("last.safetensors")).unwrap();
    assert_eq!(policy, last.policy());
    assert_eq!(policy.iteration, 3);
    let header = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    for col in [
        "reward_rg_phase",
        "policy_loss",
        "kl",
        "learning_rate",
        "action_std",
        "k_c",
        "samples_per_s",
    ] {
        assert!(
            header.lines().next().unwrap().split(',').any(|c| c == col),
            "column {col}"
        );
    }
    // TensorBoard's event file holds the same figures, one event per iteration.
    tensorboard_matches_metrics(&dir, &header);
    let last = dir.join("last.safetensors");
    succeeds(&[
        "train",
        "--resume",
        last.to_str().unwrap(),
        "--iterations",
        "4",
        "--out",
        d,
        "--quiet",
    ]);
    assert_eq!(rows("metrics.csv"), 4);
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(
        text.lines().nth(4).unwrap().starts_with("4,8192,"),
        "{text}"
    );

    // An uninterrupted 4-iteration run gives the same metrics, timing columns aside.
    let straight = dir.with_extension("straight");
    std::fs::remove_dir_all(&straight).ok();
    succeeds(&[
        "train",
        "--config",
        "configs/quick.toml",
        "--iterations",
        "4",
        "--out",
        straight.to_str().unwrap(),
        "--quiet",
    ]);
    let (resumed, uninterrupted) = (learning_columns(&dir), learning_columns(&straight));
    assert_eq!(resumed.len(), 4);
    assert_eq!(
        resumed, uninterrupted,
        "resumed and uninterrupted runs differ"
    );
    assert_eq!(last_tracking_row(&dir), last_tracking_row(&straight));

    // A metrics.csv written by another version (a column missing, one this version lacks)
    // is rewritten by column name when the run resumes.
    let metrics = dir.join("metrics.csv");
    let text = std::fs::read_to_string(&metrics).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let gone = header
        .iter()
        .position(|c| *c == "collect_env_steps_per_s")
        .unwrap();
    let older: Vec<String> = text
        .lines()
        .map(|l| {
            let mut v: Vec<&str> = l.split(',').collect();
            v.remove(gone);
            v.push(if l.starts_with("iteration") {
                "old_column"
            } else {
                "7"
            });
            v.join(",")
        })
        .collect();
    std::fs::write(&metrics, older.join("\n") + "\n").unwrap();
    succeeds(&[
        "train",
        "--resume",
        last.to_str().unwrap(),
        "--iterations",
        "5",
        "--out",
        d,
        "--quiet",
    ]);
    let text = std::fs::read_to_string(&metrics).unwrap();
    let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(lines[0], header, "this version's header");
    assert_eq!(lines.len(), 6);
    for row in &lines[1..5] {
        assert_eq!(row.len(), header.len());
        assert_eq!(row[gone], "NaN", "a column the older file lacked");
    }
    let rate: f64 = lines[5][gone].parse().unwrap();
    assert!(rate > 0.0, "the new row has its figure: {rate}");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&straight).ok();
}

#[test]
fn train_refuses_bad_input_in_one_line() {
    fails_with(
        &["train", "--config", "configs/nope.toml"],
        "configs/nope.toml: cannot read config",
    );
    fails_with(
        &["train", "--resume", "nope.safetensors"],
        "nope.safetensors: cannot read checkpoint",
    );
    fails_with(
        &[
            "train",
            "--config",
            "configs/quick.toml",
            "--iterations",
            "0",
        ],
        "--iterations: must be at least 1",
    );
    fails_with(
        &[
            "train",
            "--config",
            "configs/quick.toml",
            "--resume",
            "x.safetensors",
        ],
        "--resume",
    );
    fails_with(
        &[
            "train",
            "--config",
            "configs/quick.toml",
            "--set",
            "env.num_env=64",
        ],
        "configs/quick.toml (base configs/rhy_inc.toml) with the overrides env.num_env=64: unknown field `num_env`",
    );
    fails_with(
        &["train", "--config", "configs/quick.toml", "--set", "ppo"],
        "--set ppo: expected KEY=VALUE",
    );
    // The shipped policy is a policy file: no training state to resume or start from.
    for flag in ["--resume", "--init"] {
        let mut args = vec!["train", flag, "assets/policies/rhy_inc.safetensors"];
        if flag == "--init" {
            args.extend(["--config", "configs/quick.toml"]);
        }
        fails_with(
            &args,
            "assets/policies/rhy_inc.safetensors: is a policy file (actor and normaliser only",
        );
    }
}

/// Writes `text` as `name` in a fresh folder under the temp dir and returns its path.
fn temp_config(dir: &str, name: &str, text: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rhyloc-{dir}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_config_based_on_quick_in_pos_mode_trains_with_the_papers_pos_coefficients() {
    let quick = std::fs::canonicalize("configs/quick.toml").unwrap();
    let file = temp_config(
        "base-pos",
        "pos_quick.toml",
        &format!(
            "base = {:?}\n\n[env]\nmode = \"pos\"\n",
            quick.display().to_string()
        ),
    );
    let out = file.with_file_name("run");
    std::fs::remove_dir_all(&out).ok();
    succeeds(&[
        "train",
        "--config",
        file.to_str().unwrap(),
        "--iterations",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    // The run folder's config is the resolved one: quick's (via rhy_inc's) values, the
    // mode from the file, c from the paper's table for POS (Sec. III-E), read back as TOML.
    let text = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let t: toml::Table = toml::from_str(&text).unwrap();
    assert!(!t.contains_key("base"), "{text}");
    let c: Vec<f64> = t["reward"]["c"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    assert_eq!(c, [0.6, 1.2, 1.2, 7.5]);
    assert_eq!(t["env"]["mode"].as_str(), Some("pos"));
    assert_eq!(t["env"]["num_envs"].as_integer(), Some(64));
    assert_eq!(t["env"]["policy_dt_s"].as_float(), Some(0.01));
    // A POS network: 12 actions and 48 observations (no RG).
    let ck = std::fs::read(out.join("last.safetensors")).unwrap();
    let st = safetensors::SafeTensors::deserialize(&ck).unwrap();
    assert_eq!(st.tensor("log_std").unwrap().shape(), [12]);
    assert_eq!(st.tensor("critic.0.weight").unwrap().shape()[1], 48);
    std::fs::remove_dir_all(file.parent().unwrap()).ok();
}

#[test]
fn config_show_prints_the_resolved_chain_and_refuses_a_cycle() {
    let out = succeeds(&["config", "show", "configs/fast.toml"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with(
            "# configs/fast.toml resolved (files, base first: configs/recipe.toml, configs/fast.toml)"
        ),
        "{text}"
    );
    let t: toml::Table = toml::from_str(&text).unwrap();
    // From fast.toml, from recipe.toml, and from the mode's row of the paper's table.
    assert_eq!(t["env"]["f_max_hz"].as_float(), Some(6.0));
    assert_eq!(t["env"]["num_envs"].as_integer(), Some(512));
    assert_eq!(t["env"]["command"]["wz"].as_array().unwrap().len(), 2);
    assert_eq!(t["reward"]["c"].as_array().unwrap().len(), 4);
    let show = succeeds(&[
        "config",
        "show",
        "configs/pos.toml",
        "--set",
        "env.num_envs=32",
    ]);
    let t: toml::Table = toml::from_str(std::str::from_utf8(&show.stdout).unwrap()).unwrap();
    assert_eq!(t["env"]["num_envs"].as_integer(), Some(32));
    assert_eq!(t["reward"]["c"][3].as_float(), Some(7.5));

    let a = temp_config("cycle", "a.toml", "base = \"b.toml\"\n");
    let b = a.with_file_name("b.toml");
    std::fs::write(&b, "base = \"a.toml\"\n[env]\nseed = 1\n").unwrap();
    let e = fails(&["config", "show", a.to_str().unwrap()]);
    assert!(e.contains("`base =` makes a cycle"), "{e}");
    assert!(
        e.contains(&format!(
            "{} -> {} -> {}",
            a.display(),
            b.display(),
            a.display()
        )),
        "{e}"
    );
    // A bad value set in a base is named with the base.
    std::fs::write(&b, "[env]\nnum_envs = 0\n").unwrap();
    let e = fails(&["train", "--config", a.to_str().unwrap()]);
    assert!(
        e.contains(&format!("{} (base of {})", b.display(), a.display())),
        "{e}"
    );
    assert!(e.contains("env.num_envs"), "{e}");
    std::fs::remove_dir_all(a.parent().unwrap()).ok();
}

#[test]
fn ctrl_c_finishes_the_iteration_and_leaves_a_usable_checkpoint() {
    let dir = std::env::temp_dir().join(format!("rhyloc-sigint-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let child = Command::new(env!("CARGO_BIN_EXE_rhyloc"))
        .args([
            "train",
            "--config",
            "configs/quick.toml",
            "--iterations",
            "1000",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until training runs (the first metrics row), then interrupt.
    let metrics = dir.join("metrics.csv");
    let start = std::time::Instant::now();
    while !metrics.exists() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("interrupted after"), "{err}");
    let rows = std::fs::read_to_string(&metrics).unwrap().lines().count() - 1;
    assert!(rows < 1000);
    let ck = dir.join(format!("checkpoints/iter_{rows:06}.safetensors"));
    let back = rhyloc::ppo::checkpoint::Checkpoint::load(&ck).unwrap();
    assert_eq!(back.state.iteration, rows);
    std::fs::remove_dir_all(&dir).ok();
}

/// Checks an `eval --log` of the 11-episode evaluation against its `per_episode` results:
/// one frame set per policy step, each episode announced and closed, at i · (2 s + 1 s gap).
fn logged_episodes_match(log: &std::path::Path, per_episode: &serde_json::Value) {
    let bytes = std::fs::read(log).unwrap();
    let mut tf_times = Vec::new();
    let mut episodes = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/tf" => tf_times.push(m.log_time),
            "/episode" => episodes.push((
                m.log_time,
                serde_json::from_slice::<serde_json::Value>(&m.data).unwrap(),
            )),
            _ => {}
        }
    }
    assert_eq!(tf_times.len(), 11 * 200, "one frame set per policy step");
    assert_eq!(episodes.len(), 22, "each episode announced and closed");
    // Episode i runs from i · (2 s + 1 s gap); its closing note carries its result.
    let (t3, note3) = &episodes[6];
    assert_eq!((*t3, note3["index"].as_u64()), (9_000_000_000, Some(3)));
    assert_eq!(note3["command"], per_episode[3]["command"]);
    assert_eq!(
        episodes[7].1["result"], per_episode[3],
        "the logged episode is the evaluated one"
    );
}

/// The frames of an `eval --video` GIF at 480 × 270, read back by the gif crate's decoder:
/// the first whole, the others the rectangle that changed, 3 hundredths of a second each.
fn gif_frames(path: &std::path::Path) -> usize {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut gif = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    assert_eq!((gif.width(), gif.height()), (480, 270));
    let mut frames = 0;
    while let Some(f) = gif.read_next_frame().unwrap() {
        assert!(f.left + f.width <= 480 && f.top + f.height <= 270);
        assert_eq!(f.delay, 3, "hundredths of a second");
        if frames == 0 {
            assert_eq!((f.width, f.height), (480, 270));
        }
        frames += 1;
    }
    frames
}

#[test]
fn eval_reports_tracking_falls_and_trot_score_for_a_checkpoint() {
    let dir = std::env::temp_dir().join(format!("rhyloc-eval-{}", std::process::id()));
    train_quick(&dir, "1");
    let ck = dir.join("last.safetensors");
    let out = succeeds(&[
        "eval",
        "--checkpoint",
        ck.to_str().unwrap(),
        "--seconds",
        "2",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "e_vx",
        "e_wz",
        "falls",
        "episodes",
        "trot_score",
        "per_episode",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["episodes"], 11);
    // An untrained policy does not track 0.3–2 m/s.
    assert!(v["e_vx"].as_f64().unwrap() > 0.2, "{v}");
    // On hills with pushes; --seed draws other hills and pushes, the same seed the same
    // episodes.
    let hills = |extra: &[&str]| {
        let ck = ck.to_str().unwrap();
        let args = [
            "eval",
            "--checkpoint",
            ck,
            "--seconds",
            "2",
            "--terrain",
            "hills",
            "--pushes",
        ];
        succeeds(&[&args[..], extra].concat())
    };
    let text = hills(&[]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("trot_score"));
    let per_episode = |seed: &str| {
        let out = hills(&["--seed", seed, "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["per_episode"].clone()
    };
    let (a, b) = (per_episode("1"), per_episode("2"));
    assert!(a.as_array().is_some_and(|e| e.len() == 11), "{a}");
    assert_ne!(a, b);
    assert_eq!(a, per_episode("1"));
    // --log records the evaluation's 11 episodes one after another for Foxglove.
    let log = dir.join("eval.mcap");
    hills(&["--seed", "1", "--log", log.to_str().unwrap()]);
    logged_episodes_match(&log, &a);
    fails_with(
        &[
            "eval",
            "--checkpoint",
            ck.to_str().unwrap(),
            "--seconds",
            "2",
            "--log",
            "no/such/dir/e.mcap",
        ],
        "no/such/dir/e.mcap.tmp: cannot create log",
    );
    fails_with(
        &["eval", "--checkpoint", "x", "--bar", "--log", "e.mcap"],
        "'--bar' cannot be used with '--log <LOG>'",
    );
    // --command runs one episode; --video renders it: 2 s at a frame every third 10 ms
    // step is 66 frames, read back by the gif crate's decoder.
    let gif_path = dir.join("one.gif");
    let out = hills(&[
        "--command",
        "1,0,0.5",
        "--json",
        "--video",
        gif_path.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["episodes"], 1);
    assert_eq!(
        v["per_episode"][0]["command"],
        serde_json::json!([1.0, 0.0, 0.5])
    );
    assert_eq!(gif_frames(&gif_path), 66);
    for (flag, value, message) in [
        (
            "--video",
            "v.avi",
            "--video: v.avi: the extension must be .mp4 or .gif",
        ),
        (
            "--video",
            "no/such/dir/v.mp4",
            "no/such/dir/v.mp4.tmp: cannot create video",
        ),
        (
            "--command",
            "1,0",
            "--command 1,0: expected three numbers vx,vy,wz",
        ),
    ] {
        fails_with(
            &["eval", "--checkpoint", ck.to_str().unwrap(), flag, value],
            message,
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn eval_refuses_bad_input_in_one_line() {
    for flag in ["--checkpoint", "--policy"] {
        fails_with(
            &["eval", flag, "no.safetensors"],
            "no.safetensors: cannot read policy",
        );
    }
    fails_with(
        &["eval", "--checkpoint", "no.safetensors", "--seconds", "1"],
        "--seconds: must be in [2, 3600], got 1",
    );
    fails_with(
        &["eval", "--checkpoint", "x", "--out", "d", "--seed", "1"],
        "'--out <OUT>' cannot be used with '--seed <SEED>'",
    );
    // The figures, learning curves and sweep tables have fixed episodes: the tracking
    // evaluation's flags are refused with them rather than ignored.
    for (flag, value) in [
        ("--terrain", Some("hills")),
        ("--pushes", None),
        ("--seconds", Some("5")),
    ] {
        for mode in [
            ["--checkpoint", "x", "--out", "d"],
            ["--run", "r", "--out", "d"],
            ["--sweep", "s", "--out", "d"],
        ] {
            let mut args = vec!["eval"];
            args.extend(mode);
            args.push(flag);
            args.extend(value);
            fails_with(&args, &format!("cannot be used with '{flag}"));
        }
    }
}

#[test]
fn bench_walk_trains_evaluates_the_criterion_and_writes_the_curve() {
    let dir = std::env::temp_dir().join(format!("rhyloc-walk-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    // A budget of about one iteration: one evaluation, criterion not met.
    let out = succeeds(&[
        "bench-walk",
        "--minutes",
        "0.01",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["met_at_wall_s"].is_null(), "{v}");
    assert!(v["gait_met_at_wall_s"].is_null(), "{v}");
    let evals = v["evaluations"].as_array().unwrap();
    assert_eq!(evals.len(), 1);
    assert!(
        evals[0]["e_vx"].as_f64().unwrap() > THRESHOLD,
        "an untrained policy does not walk: {v}"
    );
    assert_eq!(evals[0]["gait_passed"], false, "{v}");
    let trot = evals[0]["trot_score"].as_f64().unwrap();
    let curve = std::fs::read_to_string(dir.join("walk_curve.csv")).unwrap();
    assert_eq!(curve.lines().count(), 2);
    assert!(
        curve.starts_with("iteration,env_steps,wall_s,e_vx,e_vx_0.5,e_vx_1.0,e_vx_1.5,falls,trot_score_1.0,passed,gait_passed\n"),
        "{curve}"
    );
    // The curve's row is the evaluation the JSON reports.
    let row: Vec<&str> = curve.lines().nth(1).unwrap().split(',').collect();
    let csv_trot: f64 = row[8].parse().unwrap();
    assert!(
        (csv_trot - trot).abs() < 1e-3,
        "CSV {csv_trot} against JSON {trot}: {v}"
    );
    assert_eq!(row[10], "false", "{curve}");
    std::fs::remove_dir_all(&dir).ok();
    fails_with(
        &["bench-walk", "--minutes", "0"],
        "--minutes: must be in [0.001, 600] min, got 0",
    );
}

/// Column `name` of a run's metrics.csv, one value per iteration.
fn metrics_column(dir: &std::path::Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).expect(name);
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

/// A schedule over iterations: the values each iteration used (metrics.csv), by hand from
/// the curves; a reward weight scheduled to 0 zeroes its term; a resumed run follows the
/// schedule as an uninterrupted one does.
#[test]
fn train_follows_its_schedule_and_resumes_on_it() {
    let dir = std::env::temp_dir().join(format!("rhyloc-schedule-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("schedule.toml");
    std::fs::write(
        &config,
        "[env]\nmode = \"rhy_inc\"\nnum_envs = 32\nhills_fraction = 0.0\n\
         [ppo]\nnum_steps = 8\ncheckpoint_every = 2\ndesired_kl = 0.0\n\
         [schedule]\nover = \"iterations\"\n\
         k_c = [[0, 0.2], [4, 0.6]]\n\
         entropy_coef = [[1, 0.01], [3, 0.0]]\n\
         learning_rate = [[0, 1e-3], [4, 2e-4]]\n\
         mirror_loss_coef = [[0, 0.0], [2, 1.0]]\n\
         [schedule.reward_weights]\nfoot_slip = [[0, 0.0], [1, 0.0], [2, -0.4]]\n",
    )
    .unwrap();
    let c = config.to_str().unwrap();
    let run = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec!["train", "--quiet", "--eval-every", "0", "--out"];
        args.push(out.to_str().unwrap());
        args.extend(extra);
        succeeds(&args);
    };
    let straight = dir.join("straight");
    run(&straight, &["--config", c, "--iterations", "4"]);
    let column = metrics_column;
    let close = |got: Vec<f64>, want: [f64; 4], name: &str| {
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() <= 1e-6 * w.abs().max(1e-3),
                "{name}: {got:?}, want {want:?}"
            );
        }
        assert_eq!(got.len(), 4, "{name}");
    };
    // Iteration i runs at x = i − 1 (iterations completed before it).
    close(
        column(&straight, "entropy_coef"),
        [0.01, 0.01, 0.005, 0.0],
        "entropy",
    );
    close(
        column(&straight, "learning_rate"),
        [1e-3, 8e-4, 6e-4, 4e-4],
        "lr",
    );
    close(
        column(&straight, "mirror_loss_coef"),
        [0.0, 0.5, 1.0, 1.0],
        "mirror",
    );
    // k_c as logged is the factor after the iteration, for the next: x = i.
    close(column(&straight, "k_c"), [0.3, 0.4, 0.5, 0.6], "k_c");
    let slip = column(&straight, "reward_foot_slip");
    assert_eq!(
        &slip[..2],
        &[0.0, 0.0],
        "weight 0 in iterations 1 and 2: {slip:?}"
    );
    assert!(slip[2] < 0.0 && slip[3] < 0.0, "{slip:?}");
    let mirror = column(&straight, "mirror_loss");
    assert_eq!(mirror[0], 0.0);
    assert!(mirror[1] > 0.0, "{mirror:?}");

    let resumed = dir.join("resumed");
    run(&resumed, &["--config", c, "--iterations", "2"]);
    let ck = resumed.join("last.safetensors");
    run(
        &resumed,
        &["--resume", ck.to_str().unwrap(), "--iterations", "4"],
    );
    for name in [
        "entropy_coef",
        "learning_rate",
        "k_c",
        "policy_loss",
        "mean_reward",
    ] {
        assert_eq!(column(&resumed, name), column(&straight, name), "{name}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `train --resume CKPT --set KEY=VALUE`: the run goes on with the changed config from its
/// next iteration (the learning rate each iteration used, by hand), records it, and refuses
/// an override that changes what the checkpoint's networks or environments are.
#[test]
fn a_resumed_run_takes_set_overrides_from_its_next_iteration() {
    let dir = std::env::temp_dir().join(format!("rhyloc-resume-set-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("c.toml");
    std::fs::write(
        &config,
        "[env]\nmode = \"rhy_inc\"\nnum_envs = 32\nhills_fraction = 0.0\n\
         [ppo]\nnum_steps = 8\ncheckpoint_every = 2\ndesired_kl = 0.0\nlearning_rate = 1e-3\n",
    )
    .unwrap();
    let out = dir.join("run");
    let o = out.to_str().unwrap();
    let base = ["train", "--quiet", "--eval-every", "0", "--out", o];
    fn joined<'a>(a: &[&'a str], b: &[&'a str]) -> Vec<&'a str> {
        [a, b].concat()
    }
    succeeds(&joined(
        &base,
        &["--config", config.to_str().unwrap(), "--iterations", "2"],
    ));
    let ck = out.join("checkpoints/iter_000002.safetensors");
    let ck = ck.to_str().unwrap();
    for (set, key) in [
        ("env.num_envs=16", "env.num_envs"),
        ("ppo.hidden=[64]", "ppo.hidden"),
        ("env.seed=7", "env.seed"),
        ("env.f_max_hz=5.0", "env.f_max_hz"),
        ("env.f_min_hz=0.5", "env.f_min_hz"),
    ] {
        fails_with(&joined(&base, &["--resume", ck, "--set", set]), key);
    }
    fails_with(
        &joined(&base, &["--resume", ck, "--set", "ppo.learning_rate=-1"]),
        "ppo.learning_rate",
    );
    let lr = "schedule.learning_rate=[[0, 5e-4], [10, 5e-4]]";
    succeeds(&joined(
        &base,
        &["--resume", ck, "--iterations", "4", "--set", lr],
    ));
    let used = metrics_column(&out, "learning_rate");
    assert_eq!(used.len(), 4);
    for (i, want) in [1e-3, 1e-3, 5e-4, 5e-4].into_iter().enumerate() {
        assert!(
            (used[i] - want).abs() < 1e-9,
            "iteration {}: {used:?}",
            i + 1
        );
    }
    let recorded = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        recorded.starts_with("# resumed from") && recorded.contains(lr),
        "{recorded}"
    );
    // The checkpoint carries the changed config, so resuming it again keeps the change.
    succeeds(&joined(
        &base,
        &[
            "--resume",
            out.join("last.safetensors").to_str().unwrap(),
            "--iterations",
            "5",
        ],
    ));
    assert!((metrics_column(&out, "learning_rate")[4] - 5e-4).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

/// `schedule.start_share`: the clock holds every curve at its first value until term 1
/// reaches the share (1.0: never, in two iterations of a robot that has not learnt to
/// walk), and counts from the iteration that met it (a share any iteration meets: from
/// iteration 1), which the run says in one line.
#[test]
fn a_gated_schedule_waits_for_its_share_then_counts_from_it() {
    let dir = std::env::temp_dir().join(format!("rhyloc-gate-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, share: &str| {
        let p = dir.join(name);
        std::fs::write(
            &p,
            format!(
                "[env]\nmode = \"rhy_inc\"\nnum_envs = 32\nhills_fraction = 0.0\n\
                 [ppo]\nnum_steps = 8\ncheckpoint_every = 2\ndesired_kl = 0.0\n\
                 [schedule]\nover = \"iterations\"\nstart_share = {share}\n\
                 entropy_coef = [[1, 0.01], [3, 0.0]]\n"
            ),
        )
        .unwrap();
        p
    };
    let train = |config: &std::path::Path, out: &str| {
        let out = dir.join(out);
        let o = succeeds(&[
            "train",
            "--quiet",
            "--eval-every",
            "0",
            "--iterations",
            "4",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        (
            metrics_column(&out, "entropy_coef"),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (never, log) = train(&write("never.toml", "1.0"), "never");
    assert_eq!(never, [0.01; 4]);
    assert!(!log.contains("the schedule starts"), "{log}");
    let (first, log) = train(&write("first.toml", "1e-9"), "first");
    // Met after iteration 1 (x = 1): iteration i runs at clock (i − 1) − 1.
    let want = [0.01, 0.01, 0.01, 0.005];
    for (g, w) in first.iter().zip(want) {
        assert!((g - w).abs() < 1e-9, "{first:?}");
    }
    assert!(
        log.contains("the schedule starts after iteration 1"),
        "{log}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `--eval-every` measures the deployment bar into bar_curve.csv (read back with its own
/// row type); `--minutes` ends the run at the first iteration past the budget.
#[test]
fn train_writes_the_bar_curve_and_stops_at_its_budget() {
    let dir = std::env::temp_dir().join(format!("rhyloc-bar-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let d = dir.to_str().unwrap();
    let base = [
        "train",
        "--config",
        "configs/quick.toml",
        "--quiet",
        "--out",
        d,
    ];
    // Every iteration is past the tiny interval: one measurement after each.
    let mut args = base.to_vec();
    args.extend(["--iterations", "2", "--eval-every", "0.00001"]);
    succeeds(&args);
    let rows: Vec<rhyloc::bar::BarRow> =
        rhyloc::files::read_csv(&dir.join(rhyloc::bar::CURVE_FILE), "curve").unwrap();
    assert_eq!(rows.iter().map(|r| r.iteration).collect::<Vec<_>>(), [1, 2]);
    let hills = rhyloc::bar::CURVE_HILLS_SEEDS as usize * 11;
    for r in &rows {
        assert_eq!(r.hills_episodes, hills, "{r:?}");
        assert!(!r.all_ok && !r.tracking_ok, "an untrained policy: {r:?}");
        assert!(r.e_vx > rhyloc::bar::E_VX_MAX_MPS, "{r:?}");
        assert_eq!(
            r.all_ok,
            r.tracking_ok && r.gait_ok && r.hills_ok && r.deploy_ok
        );
    }
    assert_eq!(rows[1].env_steps, 2 * 64 * 32);
    assert!(
        !dir.join(rhyloc::bar::BAR_POLICY_FILE).exists(),
        "nothing passed: nothing kept"
    );

    std::fs::remove_dir_all(&dir).ok();
    let budget_s = 0.6;
    let mut args = base.to_vec();
    args.extend([
        "--iterations",
        "1000",
        "--eval-every",
        "0",
        "--minutes",
        "0.01",
    ]);
    succeeds(&args);
    let wall = metrics_column(&dir, "wall_s");
    assert!(wall.len() < 1000, "{} iterations", wall.len());
    assert!(*wall.last().unwrap() >= budget_s, "{wall:?}");
    if wall.len() > 1 {
        assert!(wall[wall.len() - 2] < budget_s, "{wall:?}");
    }
    assert!(!dir.join(rhyloc::bar::CURVE_FILE).exists());
    std::fs::remove_dir_all(&dir).ok();
    fails_with(
        &["train", "--config", "configs/quick.toml", "--minutes", "0"],
        "--minutes: must be in [0.01, 1000000] min, got 0",
    );
}

const THRESHOLD: f64 = rhyloc::bench_walk::THRESHOLD_MPS;

#[test]
fn export_policy_file_round_trips_and_refuses_bad_input() {
    let dir = std::env::temp_dir().join(format!("rhyloc-policy-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("p.safetensors");
    let o = out.to_str().unwrap();
    succeeds(&[
        "export",
        "--policy",
        "assets/policies/rhy_inc.safetensors",
        "--policy-file",
        o,
    ]);
    let shipped =
        rhyloc::policy::Policy::load(std::path::Path::new("assets/policies/rhy_inc.safetensors"))
            .unwrap();
    assert_eq!(rhyloc::policy::Policy::load(&out).unwrap(), shipped);
    fails_with(
        &["export", "--policy", "no.safetensors", "--policy-file", o],
        "no.safetensors: cannot read policy",
    );
    fails_with(
        &["export", "--policy", "assets/policies/rhy_inc.safetensors"],
        "--onnx",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn export_writes_onnx_and_parity_vectors_and_refuses_bad_input() {
    let dir = std::env::temp_dir().join(format!("rhyloc-export-cli-{}", std::process::id()));
    train_quick(&dir, "1");
    let onnx = dir.join("actor.onnx");
    let out = succeeds(&[
        "export",
        "--policy",
        dir.join("last.safetensors").to_str().unwrap(),
        "--onnx",
        onnx.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["obs_dim"], 60, "{v}");
    assert!(onnx.exists() && dir.join("actor.onnx.json").exists());
    fails_with(
        &[
            "export",
            "--policy",
            "no.safetensors",
            "--onnx",
            onnx.to_str().unwrap(),
        ],
        "no.safetensors: cannot read policy",
    );
    let missing_dir = dir.join("nope/actor.onnx");
    fails_with(
        &[
            "export",
            "--policy",
            dir.join("last.safetensors").to_str().unwrap(),
            "--onnx",
            missing_dir.to_str().unwrap(),
        ],
        "cannot create",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn deploy_refuses_bad_input_in_one_line() {
    fails_with(
        &["deploy", "--sim", "--policy", "no.safetensors"],
        "no.safetensors: cannot read policy",
    );
    fails_with(
        &["deploy", "--sim", "--estimator", "oracle"],
        "invalid value 'oracle' for '--estimator",
    );
    fails_with(
        &[
            "deploy",
            "--sim",
            "--policy",
            "no.safetensors",
            "--fault",
            "melt:1",
        ],
        "unknown fault 'melt'",
    );
    fails_with(
        &["deploy", "--sim", "--duration", "0"],
        "--duration: must be in [0.1, 3600] s, got 0",
    );
    fails_with(
        &["deploy", "--sim", "--random-faults", "7"],
        "--random-faults: must be in [0.01, 6] per minute, got 7",
    );
    fails_with(
        &["deploy", "--sim", "--rearm-after", "0"],
        "--rearm-after: must be in [0.1, 60] s, got 0",
    );
    fails_with(
        &["deploy", "--sim", "--fault", "nan-frame:99"],
        "--fault nan-frame:99: joint index must be 0–11, got 99",
    );
    fails_with(
        &["deploy", "--sim", "--fault", "motor-silent:XX_knee"],
        "unknown joint 'XX_knee'",
    );
    fails_with(
        &["deploy", "--sim", "--command", "1,0"],
        "--command 1,0: expected three numbers",
    );
    fails_with(
        &["deploy", "--sim", "--duration", "2", "--score-from", "5"],
        "--score-from: must be in [0, 2] s, got 5",
    );
    fails_with(
        &[
            "deploy",
            "--sim",
            "--duration",
            "0.5",
            "--plot",
            "/no/such/dir/r.png",
        ],
        "/no/such/dir",
    );
    fails_with(&["deploy", "--policy", "x"], "--sim");
}

/// The verdict and leg the paper's rule gives a gait report's per-leg figures: a leg
/// touching down at most `DUTY_HANGING` of the time hangs (Failure II); otherwise a leg in
/// contact at least `DUTY_DRAGGING` of the time or never lifting `CLEARANCE_MIN_M` drags
/// (Failure I); the first such leg is named. A walking robot is then `rg_unused` if a
/// leg's RG sat at a bound `RG_UNUSED_BOUND_SHARE` of the time, else `vibrating` if its
/// feet landed too often, by the report's rhythm figures.
fn verdict_from_legs(gait: &serde_json::Value) -> (serde_json::Value, serde_json::Value) {
    use rhyloc::eval::gait::{
        CLEARANCE_MIN_M, DUTY_DRAGGING, DUTY_HANGING, NO_GAIT_PROGRESS_MIN, RG_UNUSED_BOUND_SHARE,
        VIBRATING_FOOTFALL_HZ, VIBRATING_TOUCHDOWNS_PER_RG_CYCLE,
    };
    let legs = gait["legs"].as_array().expect("per-leg figures");
    assert_eq!(legs.len(), 4, "{gait}");
    let duty = |l: &serde_json::Value| l["duty_factor"].as_f64().unwrap();
    let clearance = |l: &serde_json::Value| l["swing_clearance_m"].as_f64().unwrap();
    let drags =
        |l: &&serde_json::Value| duty(l) >= DUTY_DRAGGING || clearance(l) < CLEARANCE_MIN_M as f64;
    let motion = &gait["motion"];
    let mean_vx = motion["mean_vx_mps"].as_f64().unwrap();
    let command_vx = motion["command_vx_mps"].as_f64().unwrap();
    if motion["fell"].as_bool().unwrap() || legs.iter().all(|l| drags(&l)) {
        return ("no_gait".into(), serde_json::Value::Null);
    }
    if let Some(l) = legs.iter().find(|l| duty(l) <= DUTY_HANGING) {
        return ("failure_hanging".into(), l["leg"].clone());
    }
    if let Some(l) = legs.iter().find(drags) {
        return ("failure_dragging".into(), l["leg"].clone());
    }
    if mean_vx < NO_GAIT_PROGRESS_MIN * command_vx {
        return ("no_gait".into(), serde_json::Value::Null);
    }
    let rhythm = &gait["rhythm"];
    let above = |key: &str, limit: f64| rhythm[key].as_f64().is_some_and(|v| v > limit);
    if rhythm["rg_bound_share_worst_leg"]
        .as_f64()
        .is_some_and(|b| b >= RG_UNUSED_BOUND_SHARE)
    {
        return ("rg_unused".into(), serde_json::Value::Null);
    }
    if above("touchdowns_per_rg_cycle", VIBRATING_TOUCHDOWNS_PER_RG_CYCLE)
        || above("footfall_frequency_hz", VIBRATING_FOOTFALL_HZ)
    {
        return ("vibrating".into(), serde_json::Value::Null);
    }
    ("success".into(), serde_json::Value::Null)
}

#[test]
fn eval_out_writes_every_figure_and_run_writes_learning_curves() {
    let dir = std::env::temp_dir().join(format!("rhyloc-figs-{}", std::process::id()));
    train_quick(&dir, "1");
    let out = dir.join("figs");
    let r = succeeds(&[
        "eval",
        "--checkpoint",
        dir.join("last.safetensors").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let (verdict, leg) = verdict_from_legs(&v["gait"]);
    assert_eq!(v["gait"]["verdict"], verdict, "{v}");
    assert_eq!(v["gait"]["leg"], leg, "{v}");
    for f in [
        "command_tracking.csv",
        "command_tracking.png",
        "gait.json",
        "gait.csv",
        "foot_trajectory.csv",
        "foot_trajectory.png",
        "stride.csv",
        "stride.png",
        "figures.json",
    ] {
        let p = out.join(f);
        let bytes = std::fs::read(&p).unwrap_or_else(|_| panic!("{f} missing"));
        if f.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f} is not a PNG");
            assert!(bytes.len() > 10_000, "{f}: {} bytes", bytes.len());
        }
    }
    let tracking = std::fs::read_to_string(out.join("command_tracking.csv")).unwrap();
    // 8 + 9 + 9 commands × 5 repeats, plus the header.
    assert_eq!(tracking.lines().count(), 1 + 26 * 5);
    // stride.csv read back by the csv crate: the fixed column names, one row per grid
    // speed, and the columns' identities (the stride frequency is the RG's mean in an RG
    // mode; touchdowns per RG cycle = footfall frequency / RG frequency; shares in [0, 1]).
    let mut rd = csv::Reader::from_path(out.join("stride.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "commanded_vx",
            "achieved_vx",
            "stride_frequency_hz",
            "stride_length_m",
            "footfall_frequency_hz",
            "rg_frequency_hz",
            "rg_frequency_stance_hz",
            "rg_frequency_swing_hz",
            "rg_bound_share",
            "touchdowns_per_rg_cycle",
            "rg_agreement",
            "pattern",
            "duty_factor",
            "swing_share",
            "flight_share"
        ]
    );
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    let grid: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert_eq!(grid, [0.3, 0.55, 0.8, 1.05, 1.3, 1.55, 1.8, 2.0]);
    for r in &rows {
        let num = |k: usize| r[k].parse::<f64>().unwrap_or(f64::NAN);
        assert_eq!(r[2], r[5], "stride frequency is the RG's: {r:?}");
        let (ff, f_rg, per_cycle) = (num(4), num(5), num(9));
        if f_rg > 0.5 {
            let want = ff / f_rg;
            assert!((per_cycle - want).abs() < 1e-3 * (1.0 + want), "{r:?}");
        }
        for k in [8, 10, 12, 13, 14] {
            assert!((0.0..=1.0).contains(&num(k)), "column {k}: {r:?}");
        }
        assert!((0.0..=4.0).contains(&f_rg), "{r:?}");
        assert!(!r[11].is_empty(), "{r:?}");
    }
    // Learning curves of the run (its tracking.csv has the one checkpoint's row).
    let curves = dir.join("curves");
    succeeds(&[
        "eval",
        "--run",
        dir.to_str().unwrap(),
        "--run",
        dir.to_str().unwrap(),
        "--out",
        curves.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(curves.join("learning_curves.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((row[0], row[1], row[2]), ("rhy_inc", "1", "2"), "{csv}");
    assert_eq!(row[4], "0.00000", "two copies of one run: no spread");
    assert!(curves.join("learning_curves.png").exists());
    fails_with(
        &["eval", "--run", "no/such/run"],
        "no/such/run/config.toml: cannot read",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sweep_set_overrides_reach_every_job_config_and_the_plan() {
    let dir = std::env::temp_dir().join(format!("rhyloc-sweep-set-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let d = dir.to_str().unwrap();
    let sweep = |phases: &str| {
        vec![
            "sweep".to_string(),
            "--config".into(),
            "configs/recipe.toml".into(),
            "--set".into(),
            format!("env.rg_initial_phases={phases}"),
            "--set".into(),
            "env.command.vx=[0.3, 1.0]".into(),
            "--seeds".into(),
            "0,3".into(),
            "--out".into(),
            d.into(),
        ]
    };
    succeeds(&as_str(&sweep("uniform")));
    let recipe = rhyloc::config::Config::load(std::path::Path::new("configs/recipe.toml")).unwrap();
    assert_eq!(
        recipe.env.rg_initial_phases,
        rhyloc::rhythm::InitialPhases::Trot
    );
    for seed in [0, 3] {
        let name = format!("configs/{}_s{seed}.toml", recipe.env.mode.name());
        let text = std::fs::read_to_string(dir.join(&name)).unwrap();
        let cfg = rhyloc::config::Config::parse(&text, &name).unwrap();
        assert_eq!(
            cfg.env.rg_initial_phases,
            rhyloc::rhythm::InitialPhases::Uniform
        );
        assert_eq!(cfg.env.command.vx, [0.3, 1.0]);
        assert_eq!(cfg.env.seed, seed);
        // Everything else is the recipe's.
        let mut back = cfg.clone();
        back.env.rg_initial_phases = recipe.env.rg_initial_phases;
        back.env.command.vx = recipe.env.command.vx;
        back.env.seed = recipe.env.seed;
        assert_eq!(back, recipe, "{name}");
    }
    let plan: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(
        plan["overrides"],
        serde_json::json!(["env.rg_initial_phases=uniform", "env.command.vx=[0.3, 1.0]"])
    );
    // The same folder with other overrides is another study.
    fails_with(&as_str(&sweep("trot")), "holds another sweep");
    std::fs::remove_dir_all(&dir).ok();
}

/// `--run`: a one-job sweep of 2 iterations into `one`, interrupted after 1 (its line run
/// with `--iterations 1`), counts as unfinished and continues from its checkpoint when the
/// sweep runs again. Returns the sweep's `--run` command line.
fn interrupted_job_continues(one: &std::path::Path) -> Vec<String> {
    let one_sweep = |iterations: &str| one_sweep_args(one, iterations);
    succeeds(&as_str(&one_sweep("2")));
    let line = std::fs::read_to_string(one.join("jobs.txt")).unwrap();
    let cut = line.trim().replace("--iterations 2", "--iterations 1");
    let status = Command::new("sh")
        .arg("-c")
        .arg(&cut)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .unwrap();
    assert!(status.success(), "{cut}");
    let r = succeeds(&["eval", "--sweep", one.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["rows"][0]["iteration"], 1);
    assert_eq!(v["rows"][0]["verdict"], "unfinished", "{v}");
    let mut run = one_sweep("2");
    run.extend(["--run", "-j", "2"].map(String::from));
    let r = succeeds(&as_str(&run));
    assert!(String::from_utf8_lossy(&r.stderr).contains("job 1/1 rhy_inc_s3 done"));
    let metrics = std::fs::read_to_string(one.join("runs/rhy_inc_s3/metrics.csv")).unwrap();
    assert_eq!(
        metrics.lines().count(),
        3,
        "header and iterations 1 and 2: {metrics}"
    );
    let log = std::fs::read_to_string(one.join("logs/rhy_inc_s3.log")).unwrap();
    assert!(log.contains("done after 2 iterations"), "{log}");
    run
}

/// Two experiments side by side (`dir`, named `experiment`, and `one`) need a common
/// `--out`; each keeps its name.
fn two_experiments_keep_their_names(
    dir: &std::path::Path,
    one: &std::path::Path,
    experiment: &str,
) {
    let d = dir.to_str().unwrap();
    fails_with(
        &["eval", "--sweep", d, "--sweep", one.to_str().unwrap()],
        "--out",
    );
    let both = dir.join("both");
    let r = succeeds(&[
        "eval",
        "--sweep",
        d,
        "--sweep",
        one.to_str().unwrap(),
        "--out",
        both.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let experiments: Vec<&str> = v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["experiment"].as_str().unwrap())
        .collect();
    assert_eq!(experiments, [experiment, experiment, "one"], "{v}");
    assert_eq!(v["modes"][2]["unfinished"], 0, "{v}");
}

/// `rhyloc sweep` of configs/quick.toml, seed 3 only, `iterations` long, into `one`.
fn one_sweep_args(one: &std::path::Path, iterations: &str) -> Vec<String> {
    [
        "sweep",
        "--config",
        "configs/quick.toml",
        "--seeds",
        "3",
        "--iterations",
        iterations,
        "--out",
        one.to_str().unwrap(),
    ]
    .map(String::from)
    .to_vec()
}

/// The one-job sweep `one`, finished by `run` (its `--run` command line), keeps its job's
/// verdict beside the run: with the run's checkpoints deleted the table reads the same row
/// from it, and running the sweep again does not train the job afresh.
fn kept_verdict_outlives_the_checkpoints(one: &std::path::Path, run: &[String]) {
    let one_dir = one.to_str().unwrap();
    let run3 = one.join("runs/rhy_inc_s3");
    let row_of = |args: &[&str]| -> serde_json::Value {
        let r = succeeds(args);
        let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
        v["rows"][0].clone()
    };
    let measured = row_of(&["eval", "--sweep", one_dir, "--json"]);
    assert_eq!(measured["kept"], false, "{measured}");
    assert!(run3.join("verdict.json").exists());
    assert_eq!(measured["legs"].as_array().unwrap().len(), 4, "{measured}");
    std::fs::remove_file(run3.join("last.safetensors")).unwrap();
    std::fs::remove_file(run3.join("policy.safetensors")).ok();
    std::fs::remove_dir_all(run3.join("checkpoints")).ok();
    let kept = row_of(&["eval", "--sweep", one_dir, "--json"]);
    assert_eq!(kept["kept"], true, "{kept}");
    for key in [
        "iteration",
        "verdict",
        "leg",
        "trot_score",
        "pattern",
        "pairs",
        "legs",
        "e_vx",
        "e_wz",
    ] {
        assert_eq!(kept[key], measured[key], "{key}: {kept} / {measured}");
    }
    let runs_csv = std::fs::read_to_string(one.join("sweep_runs.csv")).unwrap();
    let header: Vec<&str> = runs_csv.lines().next().unwrap().split(',').collect();
    let cells: Vec<&str> = runs_csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(header.len(), cells.len(), "{runs_csv}");
    let col = |name: &str| cells[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(col("verdict"), measured["verdict"].as_str().unwrap());
    assert_eq!(col("pattern"), measured["pattern"].as_str().unwrap());
    assert_eq!(
        col("touchdowns_RL"),
        measured["legs"][3]["touchdowns"].to_string()
    );
    let metrics_before = std::fs::read(run3.join("metrics.csv")).unwrap();
    let r = succeeds(&as_str(run));
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("job 1/1 rhy_inc_s3 kept, not run"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(!run3.join("last.safetensors").exists(), "not retrained");
    assert_eq!(
        std::fs::read(run3.join("metrics.csv")).unwrap(),
        metrics_before
    );
    // A kept verdict that cannot be read is named, never a reason to retrain over it.
    std::fs::write(run3.join("verdict.json"), "{").unwrap();
    fails_with(&as_str(run), "verdict.json");
    fails_with(&["eval", "--sweep", one_dir], "verdict.json");
}

#[test]
fn sweep_writes_runnable_jobs_and_eval_sweep_tabulates_them() {
    let dir = std::env::temp_dir().join(format!("rhyloc-sweep-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let d = dir.to_str().unwrap();
    succeeds(&[
        "sweep",
        "--config",
        "configs/quick.toml",
        "--seeds",
        "0..1",
        "--modes",
        "pos,rhy_inc",
        "--reward-weight-noise",
        "0.3",
        "--iterations",
        "1",
        "--out",
        d,
    ]);
    let jobs = std::fs::read_to_string(dir.join("jobs.txt")).unwrap();
    let lines: Vec<&str> = jobs.lines().collect();
    assert_eq!(lines.len(), 4, "{jobs}");
    assert!(lines[0].contains("configs/pos_s0_w0.toml") && lines[0].contains("--iterations 1"));
    let noised = std::fs::read_to_string(dir.join("configs/rhy_inc_s1_w0.toml")).unwrap();
    let cfg = rhyloc::config::Config::parse(&noised, "job config").unwrap();
    assert_eq!(cfg.env.seed, 1);
    assert_ne!(
        cfg.reward.weights.get("foot_stance").unwrap(),
        1.0,
        "term 7 noised"
    );
    assert_eq!(
        cfg.reward.weights.get("balance").unwrap(),
        1.3,
        "term 4 not"
    );
    // A job line runs as written, from the crate root as a user would.
    let status = Command::new("sh")
        .arg("-c")
        .arg(lines[0])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .unwrap();
    assert!(status.success(), "{}", lines[0]);
    assert!(dir.join("runs/pos_s0_w0/last.safetensors").exists());
    let r = succeeds(&["eval", "--sweep", d, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2, "{v}");
    assert_eq!(modes[0]["mode"], "pos");
    assert_eq!(modes[0]["jobs"], 2);
    assert_eq!(modes[0]["unfinished"], 1, "one of pos's two jobs ran");
    assert_eq!(modes[1]["unfinished"], 2);
    let finished = &v["rows"][0];
    assert_eq!(finished["iteration"], 1);
    // The sweep table's verdict is the one `eval --out` gives the same checkpoint.
    let job = dir.join("runs/pos_s0_w0/last.safetensors");
    let figs = dir.join("figs");
    let e = succeeds(&[
        "eval",
        "--checkpoint",
        job.to_str().unwrap(),
        "--out",
        figs.to_str().unwrap(),
        "--json",
    ]);
    let ev: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    assert_eq!(
        finished["verdict"], ev["gait"]["verdict"],
        "{finished} / {ev}"
    );
    assert_eq!(finished["leg"], ev["gait"]["leg"], "{finished} / {ev}");
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let experiment = dir.file_name().unwrap().to_str().unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "experiment,mode,jobs,success,failure_dragging,failure_hanging,no_gait,rg_unused,\
         vibrating,unfinished"
    );
    assert!(
        csv.lines()
            .nth(2)
            .unwrap()
            .starts_with(&format!("{experiment},rhy_inc,2,0,0,0,0,0,0,2")),
        "{csv}"
    );
    // Running a finished job's line again does nothing and keeps its checkpoint.
    let before = std::fs::read(&job).unwrap();
    let again = Command::new("sh")
        .arg("-c")
        .arg(lines[0])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(again.status.success());
    assert!(
        String::from_utf8_lossy(&again.stderr).contains("nothing to do"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(std::fs::read(&job).unwrap(), before);
    let png = std::fs::read(dir.join("sweep.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(dir.join("sweep_runs.csv").exists());

    let one = dir.join("one");
    let run = interrupted_job_continues(&one);
    let one_sweep = |iterations: &str| one_sweep_args(&one, iterations);
    // Another plan in the same folder is refused rather than mixed in.
    fails_with(&as_str(&one_sweep("3")), "holds another sweep");
    two_experiments_keep_their_names(&dir, &one, experiment);

    kept_verdict_outlives_the_checkpoints(&one, &run);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_refuses_a_thread_count_out_of_range() {
    fails_with(
        &["bench", "--threads", "5000"],
        "--threads: must be in [0, 1024], got 5000",
    );
}

#[test]
fn sweep_refuses_bad_input_in_one_line() {
    fails_with(
        &[
            "sweep",
            "--config",
            "configs/quick.toml",
            "--seeds",
            "5..2",
            "--out",
            "runs/never-written",
        ],
        "--seeds: empty range",
    );
    fails_with(
        &[
            "sweep",
            "--config",
            "configs/quick.toml",
            "--modes",
            "pos,trot",
            "--out",
            "runs/never-written",
        ],
        "--modes: \"trot\" is not a mode",
    );
    fails_with(
        &["eval", "--sweep", "no/such/sweep"],
        "no/such/sweep/sweep.json: cannot read the sweep",
    );
}

#[test]
fn a_command_outside_the_trained_range_runs_with_one_warning_naming_the_range() {
    // quick.toml's v̂x range [0.3, 2] with its upper end scheduled 0.6 -> 1.2 m/s over 4
    // iterations: after 2 the policy has been trained on v̂x 0.3 to 0.9 m/s.
    let dir = std::env::temp_dir().join(format!("rhyloc-range-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let quick = std::fs::canonicalize("configs/quick.toml").unwrap();
    let cfg = dir.join("c.toml");
    std::fs::write(
        &cfg,
        format!(
            "base = {:?}\n[schedule]\nover = \"iterations\"\ncommand_vx_max = [[0, 0.6], [4, 1.2]]\n",
            quick.display().to_string()
        ),
    )
    .unwrap();
    let run = dir.join("run");
    succeeds(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--iterations",
        "2",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
        "--eval-every",
        "0",
    ]);
    let p = run.join("policy.safetensors");
    let p = p.to_str().unwrap();
    let stderr = |args: &[&str]| String::from_utf8_lossy(&succeeds(args).stderr).into_owned();
    let warned = stderr(&[
        "eval",
        "--checkpoint",
        p,
        "--command",
        "1,0,0",
        "--seconds",
        "2",
    ]);
    let lines: Vec<&str> = warned.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(lines.len(), 1, "{warned}");
    assert!(
        lines[0].contains("trained on vx 0.3 to 0.9 m/s, vy -1 to 1 m/s, wz -1 to 1 rad/s")
            && lines[0].contains("(vx 1 m/s at 0 s)"),
        "{warned}"
    );
    let quiet = stderr(&[
        "eval",
        "--checkpoint",
        p,
        "--command",
        "0.9,0,0",
        "--seconds",
        "2",
    ]);
    assert!(!quiet.contains("warning"), "{quiet}");
    let deployed = stderr(&[
        "deploy",
        "--sim",
        "--policy",
        p,
        "--command",
        "0.5,0,1.5",
        "--duration",
        "0.2",
    ]);
    assert!(deployed.contains("(wz 1.5 rad/s at 0 s)"), "{deployed}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn train_init_starts_a_new_run_from_a_checkpoints_networks() {
    let dir = std::env::temp_dir().join(format!("rhyloc-init-{}", std::process::id()));
    train_quick(&dir, "1");
    let from = dir.join("last.safetensors");
    let tuned = dir.join("tuned");
    succeeds(&[
        "train",
        "--config",
        "configs/quick.toml",
        "--init",
        from.to_str().unwrap(),
        "--iterations",
        "1",
        "--out",
        tuned.to_str().unwrap(),
        "--quiet",
    ]);
    let load = |p: &std::path::Path| rhyloc::ppo::checkpoint::Checkpoint::load(p).unwrap();
    let (a, b) = (load(&from), load(&tuned.join("last.safetensors")));
    assert_eq!(b.state.iteration, 1, "iterations start afresh");
    assert_eq!(b.state.env_steps, a.state.env_steps);
    assert_eq!(
        b.state.normalizer_count,
        2.0 * a.state.normalizer_count,
        "the normaliser carries on from the checkpoint's"
    );
    assert_eq!(b.adam.t, a.adam.t * 2, "so do Adam's moments");
    let header = std::fs::read_to_string(tuned.join("config.toml")).unwrap();
    assert!(header.starts_with("# initialised from "), "{header}");
    fails_with(
        &[
            "train",
            "--config",
            "configs/pos.toml",
            "--init",
            from.to_str().unwrap(),
            "--out",
            tuned.to_str().unwrap(),
        ],
        "initialised from it: the checkpoint's env.mode is RhyInc, the config asks for Pos",
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The defaults are compiled into the binary: in an empty folder, away from the checkout,
/// `deploy --sim` runs the shipped policy on the bundled robot and `sim` finds the robot.
#[test]
fn the_defaults_work_from_an_empty_folder() {
    let dir = std::env::temp_dir().join(format!("rhyloc-empty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_rhyloc"))
            .args(args)
            .current_dir(&dir)
            .output()
            .expect("runs rhyloc");
        assert!(
            out.status.success(),
            "{args:?} in an empty folder: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    };
    let out = run(&["deploy", "--sim", "--duration", "1", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["fell"], false, "{v}");
    assert_eq!(v["duration_s"], 1.0, "{v}");
    run(&["sim", "--gait", "stand", "--seconds", "0.5"]);
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing written without --log or --out"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn deploy_reports_the_rhythm_before_and_during_a_drag_and_plots_it() {
    let dir = std::env::temp_dir().join(format!("rhyloc-drag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("rhythm.png");
    let out = succeeds(&[
        "deploy",
        "--sim",
        "--duration",
        "4",
        "--drag",
        "-20,0@2-3.5",
        "--plot",
        png.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for part in ["run", "before_window", "in_window"] {
        let p = &v["rhythm"][part];
        let get = |k: &str| p[k].as_f64().unwrap_or_else(|| panic!("{part}.{k}: {v}"));
        let share = get("swing_share");
        assert!(share > 0.0 && share < 1.0, "{part}: {v}");
        // The shipped policy's f_max is 4 Hz; the mean over all legs is a weighted mean of
        // the stance legs' and the swing legs' means.
        let (f, stance, swing) = (get("freq_hz"), get("freq_stance_hz"), get("freq_swing_hz"));
        assert!(f > 0.0 && f <= 4.0 + 1e-6, "{part}: {v}");
        assert!(
            f >= stance.min(swing) - 1e-9 && f <= stance.max(swing) + 1e-9,
            "{part}: {v}"
        );
        let flight = get("flight_share");
        assert!((0.0..=1.0).contains(&flight), "{part}: {v}");
    }
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // Without --drag there are no windows.
    let out = succeeds(&["deploy", "--sim", "--duration", "1.5", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["rhythm"]["before_window"].is_null() && v["rhythm"]["run"].is_object());
    std::fs::remove_dir_all(&dir).ok();
}

/// `train` without `--config` runs the recipe compiled into the binary, from any folder:
/// the run's config is the one `--config configs/recipe.toml` gives.
#[test]
fn train_without_a_config_runs_the_bundled_recipe() {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("train_bundled_recipe");
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    let one = ["--iterations", "1", "--eval-every", "0", "--quiet", "--out"];
    // In a folder without configs/: only the binary has the recipe.
    let out = Command::new(env!("CARGO_BIN_EXE_rhyloc"))
        .arg("train")
        .args(one)
        .arg("bundled")
        .current_dir(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("training the bundled recipe (configs/recipe.toml)"),
        "{err}"
    );
    let from_file = d.join("from_file");
    let mut args = vec!["train", "--config", "configs/recipe.toml"];
    args.extend(one);
    args.push(from_file.to_str().unwrap());
    succeeds(&args);
    let load = |p: std::path::PathBuf| rhyloc::config::Config::load(&p).unwrap();
    assert_eq!(
        load(d.join("bundled/config.toml")),
        load(from_file.join("config.toml"))
    );
}
