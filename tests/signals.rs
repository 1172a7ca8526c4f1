//! SIGINT and SIGTERM stop `deploy` and `eval` at the next control step: the process exits
//! 128 + the signal's number within 0.5 s, and its MCAP log (or MP4 video) is finalised
//! under its final name, read back in full by the `mcap` (or `mp4`) crate's own reader.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Most a stopped run may take from the signal to its exit.
const EXIT_WITHIN: Duration = Duration::from_millis(500);
/// How long the run goes before the signal.
const RUN_FOR: Duration = Duration::from_secs(2);

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Starts rhyloc with SIGINT at its default in the child (a test harness may run with it
/// ignored, and the handler must not pass for that reason: `pre_exec` resets it).
fn spawn(args: &[&str]) -> Child {
    use std::os::unix::process::CommandExt;
    let mut c = Command::new(env!("CARGO_BIN_EXE_rhyloc"));
    c.args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        c.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
            Ok(())
        });
    }
    c.spawn().expect("runs rhyloc")
}

/// A realtime simulated deploy of 60 s logging to `log`, started by [`spawn`].
fn spawn_logged_deploy(log: &Path) -> Child {
    spawn(&[
        "deploy",
        "--sim",
        "--realtime",
        "--duration",
        "60",
        "--log",
        log.to_str().unwrap(),
    ])
}

/// Sends `sig` after [`RUN_FOR`] and returns the exit code, asserting it came within
/// [`EXIT_WITHIN`], and the stderr.
fn stop_with(mut child: Child, sig: i32) -> (i32, String) {
    std::thread::sleep(RUN_FOR);
    assert!(
        child.try_wait().unwrap().is_none(),
        "ended before the signal"
    );
    let sent = Instant::now();
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, sig) };
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            sent.elapsed() < EXIT_WITHIN,
            "still running {:?} after the signal",
            sent.elapsed()
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    (status.code().unwrap_or(-1), err)
}

/// Every message of the MCAP file at `path` by the mcap crate's stream reader, and its
/// summary's message count, which the writer writes only when it finishes.
fn read_log(path: &Path) -> (u64, u64) {
    let bytes = std::fs::read(path).expect("the log is under its final name");
    let mut streamed = 0u64;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        m.expect("a complete message");
        streamed += 1;
    }
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finalised log has a summary");
    let counted = summary.stats.expect("statistics").message_count;
    (streamed, counted)
}

#[test]
fn deploy_finalises_its_log_on_sigint_and_sigterm() {
    let d = scratch("signals_deploy");
    for (sig, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        let log = d.join(format!("run_{sig}.mcap"));
        let child = spawn_logged_deploy(&log);
        let (got, err) = stop_with(child, sig);
        assert_eq!(got, code, "{err}");
        assert!(err.contains("stopped by SIG"), "{err}");
        let (streamed, counted) = read_log(&log);
        // 2 s at 100 Hz of ten JSON channels and the robot's view at least.
        assert!(streamed > 1000, "{streamed} messages");
        assert_eq!(streamed, counted);
        assert!(!log.with_extension("mcap.tmp").exists());
    }
}

#[test]
fn eval_finalises_its_log_and_its_video_on_sigint() {
    let d = scratch("signals_eval");
    let log = d.join("eval.mcap");
    let child = spawn(&[
        "eval",
        "--checkpoint",
        "assets/policies/rhy_inc.safetensors",
        "--command",
        "1,0,0",
        "--seconds",
        "3600",
        "--log",
        log.to_str().unwrap(),
    ]);
    let (got, err) = stop_with(child, libc::SIGINT);
    assert_eq!(got, 130, "{err}");
    let (streamed, counted) = read_log(&log);
    assert!(streamed > 100, "{streamed} messages");
    assert_eq!(streamed, counted);
    let video = d.join("eval.mp4");
    let child = spawn(&[
        "eval",
        "--checkpoint",
        "assets/policies/rhy_inc.safetensors",
        "--command",
        "1,0,0",
        "--seconds",
        "3600",
        "--video",
        video.to_str().unwrap(),
    ]);
    let (got, err) = stop_with(child, libc::SIGINT);
    assert_eq!(got, 130, "{err}");
    let bytes = std::fs::read(&video).expect("the video is under its final name");
    let mp4 = mp4::Mp4Reader::read_header(std::io::Cursor::new(&bytes), bytes.len() as u64)
        .expect("a finalised MP4");
    let track = mp4.tracks().values().next().expect("one track");
    assert!(track.sample_count() > 10, "{} frames", track.sample_count());
}

/// After SIGKILL the log is on disk as `F.mcap.tmp`: the mcap crate's stream reader reads
/// it up to the cut, at least 1 s of messages, and `rhyloc log recover` writes it again
/// whole (summary and footer) as F, with the same messages.
#[test]
fn a_killed_deploy_leaves_a_log_that_log_recover_finalises() {
    let d = scratch("signals_kill");
    let log = d.join("killed.mcap");
    let mut child = spawn_logged_deploy(&log);
    std::thread::sleep(RUN_FOR);
    child.kill().unwrap();
    child.wait().unwrap();
    let partial = log.with_extension("mcap.tmp");
    let bytes = std::fs::read(&partial).expect("the partial log stays under .mcap.tmp");
    let (mut n, mut first, mut last) = (0u64, u64::MAX, 0u64);
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let Ok(m) = m else { break };
        n += 1;
        first = first.min(m.log_time);
        last = last.max(m.log_time);
    }
    let span_s = (last - first) as f64 * 1e-9;
    assert!(span_s >= 1.0, "{n} messages over {span_s} s");
    assert!(
        !matches!(mcap::Summary::read(&bytes), Ok(Some(_))),
        "a cut log has no summary"
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rhyloc"))
        .args(["log", "recover", partial.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["messages"], n);
    assert_eq!(r["path"], log.to_str().unwrap());
    let (streamed, counted) = read_log(&log);
    assert_eq!((streamed, counted), (n, n));
}

/// A file that is not MCAP is refused in one line naming it.
#[test]
fn log_recover_refuses_a_file_that_is_not_mcap() {
    let d = scratch("signals_recover_bad");
    let f = d.join("text.mcap.tmp");
    std::fs::write(&f, "not a log").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rhyloc"))
        .args(["log", "recover", f.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("text.mcap.tmp") && err.contains("not an MCAP log"),
        "{err}"
    );
    assert!(!d.join("text.mcap").exists());
}
