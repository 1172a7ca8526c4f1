//! Keyboard teleop for `rhyloc deploy --sim --realtime --teleop`: the arrow keys change v̂x
//! and ω̂z, `a`/`d` change v̂y, space stops, `q` (or Esc, or Ctrl-C) quits. Each press
//! nudges the command one step, clamped to the ranges the policy was trained on (plain
//! terminals report presses, not releases). [`apply_key`] is the whole mapping; [`spawn`]
//! reads the terminal in raw mode on its own thread and restores it on exit, Ctrl-C and
//! panics included.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crossterm::event::{self, Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// Presses per unit: v̂x and v̂y by 0.1 m/s, ω̂z by 0.1 rad/s a press.
pub const PRESSES_PER_UNIT: [f32; 3] = [10.0, 10.0, 10.0];
/// How long the key thread waits for a key before checking whether to stop.
const POLL: Duration = Duration::from_millis(50);

/// The command the loop reads each period, and whether the operator quit.
#[derive(Debug, Default)]
pub struct LiveCommand {
    command: Mutex<[f32; 3]>,
    quit: AtomicBool,
}

impl LiveCommand {
    pub fn new(command: [f32; 3]) -> Self {
        LiveCommand {
            command: Mutex::new(command),
            quit: AtomicBool::new(false),
        }
    }

    pub fn get(&self) -> [f32; 3] {
        *self.command.lock().expect("teleop lock")
    }

    pub fn set(&self, c: [f32; 3]) {
        *self.command.lock().expect("teleop lock") = c;
    }

    pub fn quit(&self) {
        self.quit.store(true, Ordering::SeqCst);
    }

    pub fn has_quit(&self) -> bool {
        self.quit.load(Ordering::SeqCst)
    }
}

/// What a key does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyAction {
    /// The new command (v̂x, v̂y, ω̂z).
    Command([f32; 3]),
    Quit,
    Ignore,
}

/// The command after `key`, each axis clamped to `ranges` (v̂x, v̂y, ω̂z: [lo, hi]). Space
/// sets the command to the nearest point of the ranges to zero (the robot stands if the
/// policy was trained to, else walks as slowly as it was).
pub fn apply_key(command: [f32; 3], key: &KeyEvent, ranges: [[f32; 2]; 3]) -> KeyAction {
    if key.kind == KeyEventKind::Release {
        return KeyAction::Ignore;
    }
    let nudge = |axis: usize, sign: f32| {
        let mut c = command;
        c[axis] += sign / PRESSES_PER_UNIT[axis];
        c
    };
    let c = match key.code {
        KeyCode::Char('c') if key.modifiers.contains(KeyModifiers::CONTROL) => {
            return KeyAction::Quit;
        }
        KeyCode::Char('q') | KeyCode::Esc => return KeyAction::Quit,
        KeyCode::Up => nudge(0, 1.0),
        KeyCode::Down => nudge(0, -1.0),
        KeyCode::Left => nudge(2, 1.0),
        KeyCode::Right => nudge(2, -1.0),
        KeyCode::Char('a') => nudge(1, 1.0),
        KeyCode::Char('d') => nudge(1, -1.0),
        KeyCode::Char(' ') => [0.0; 3],
        _ => return KeyAction::Ignore,
    };
    KeyAction::Command(std::array::from_fn(|i| {
        let v = c[i].clamp(ranges[i][0], ranges[i][1]);
        // Sums of steps drift in f32: back to the nearest step.
        (v * PRESSES_PER_UNIT[i]).round() / PRESSES_PER_UNIT[i]
    }))
}

/// The status line: the command in force.
pub fn status(c: [f32; 3]) -> String {
    format!(
        "\rcommand  vx {:+.2} m/s  vy {:+.2} m/s  wz {:+.2} rad/s   (arrows, a/d, space, q)  ",
        c[0], c[1], c[2]
    )
}

/// Raw mode, undone when dropped.
struct RawMode;

impl RawMode {
    fn enter() -> std::io::Result<Self> {
        crossterm::terminal::enable_raw_mode()?;
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let _ = crossterm::terminal::disable_raw_mode();
            previous(info);
        }));
        Ok(RawMode)
    }
}

impl Drop for RawMode {
    fn drop(&mut self) {
        let _ = crossterm::terminal::disable_raw_mode();
        let _ = std::io::stderr().write_all(b"\r\n");
    }
}

/// Puts the terminal in raw mode and reads keys on a thread until `live` quits (a key, or
/// the loop's end); the terminal is restored when the thread ends. Fails, naming why,
/// when there is no terminal.
pub fn spawn(
    live: Arc<LiveCommand>,
    ranges: [[f32; 2]; 3],
) -> Result<std::thread::JoinHandle<()>, crate::Error> {
    let raw = RawMode::enter().map_err(|e| {
        crate::Error::invalid("teleop", format!("needs a terminal for the keys ({e})"))
    })?;
    Ok(std::thread::spawn(move || {
        let _raw = raw;
        let mut err = std::io::stderr();
        let _ = err.write_all(status(live.get()).as_bytes());
        while !live.has_quit() {
            let Ok(true) = event::poll(POLL) else {
                continue;
            };
            let Ok(Event::Key(key)) = event::read() else {
                continue;
            };
            match apply_key(live.get(), &key, ranges) {
                KeyAction::Command(c) => {
                    live.set(c);
                    let _ = err.write_all(status(c).as_bytes());
                }
                KeyAction::Quit => live.quit(),
                KeyAction::Ignore => {}
            }
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    const RANGES: [[f32; 2]; 3] = [[0.3, 2.0], [-1.0, 1.0], [-1.0, 1.0]];

    #[test]
    fn keys_nudge_the_command_within_the_trained_ranges() {
        let c = [1.0, 0.0, 0.0];
        let got = |code| match apply_key(c, &key(code), RANGES) {
            KeyAction::Command(c) => c,
            other => panic!("{other:?}"),
        };
        assert_eq!(got(KeyCode::Up), [1.1, 0.0, 0.0]);
        assert_eq!(got(KeyCode::Down), [0.9, 0.0, 0.0]);
        assert_eq!(got(KeyCode::Left), [1.0, 0.0, 0.1]);
        assert_eq!(got(KeyCode::Right), [1.0, 0.0, -0.1]);
        assert_eq!(got(KeyCode::Char('a')), [1.0, 0.1, 0.0]);
        assert_eq!(got(KeyCode::Char('d')), [1.0, -0.1, 0.0]);
        // Space: as close to standing as the ranges allow (v̂x ≥ 0.3 here).
        assert_eq!(got(KeyCode::Char(' ')), [0.3, 0.0, 0.0]);
        // Clamped at the ranges' ends, on the step grid after many presses.
        let mut c = [1.0, 0.0, 0.0];
        for _ in 0..40 {
            if let KeyAction::Command(n) = apply_key(c, &key(KeyCode::Up), RANGES) {
                c = n;
            }
        }
        assert_eq!(c, [2.0, 0.0, 0.0]);
        for _ in 0..7 {
            if let KeyAction::Command(n) = apply_key(c, &key(KeyCode::Down), RANGES) {
                c = n;
            }
        }
        assert_eq!(c, [1.3, 0.0, 0.0]);
    }

    #[test]
    fn q_esc_and_ctrl_c_quit_and_other_keys_do_nothing() {
        let c = [1.0, 0.0, 0.0];
        for k in [
            key(KeyCode::Char('q')),
            key(KeyCode::Esc),
            KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL),
        ] {
            assert_eq!(apply_key(c, &k, RANGES), KeyAction::Quit, "{k:?}");
        }
        assert_eq!(
            apply_key(c, &key(KeyCode::Char('c')), RANGES),
            KeyAction::Ignore
        );
        assert_eq!(
            apply_key(c, &key(KeyCode::Enter), RANGES),
            KeyAction::Ignore
        );
        let mut release = key(KeyCode::Up);
        release.kind = KeyEventKind::Release;
        assert_eq!(apply_key(c, &release, RANGES), KeyAction::Ignore);
        assert!(status([1.0, -0.1, 0.5]).contains("vx +1.00 m/s  vy -0.10 m/s  wz +0.50 rad/s"));
    }
}
