//! `rhyloc robot init`: profiles written from URDFs the tests write themselves (the
//! A1-class robot with its base frame turned as PyBullet's Laikago's, its right ab/ad axes
//! reversed, continuous knees, thighs without an inertia) and from the bundled robots. The
//! written profile must give the robot the URDF describes (the turned and reversed one is
//! the bundled A1-class model to rounding), and the robot must stand on it.

use std::path::{Path, PathBuf};

#[path = "common/cli.rs"]
mod run;
use run::{fails, succeeds};

use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use rhyloc::robot::{self, RobotModel};

fn asset(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `text` with `from` replaced by `to` inside the `<joint name="JOINT" …</joint>` block.
fn in_joint(text: &str, joint: &str, from: &str, to: &str) -> String {
    let start = text
        .find(&format!("<joint name=\"{joint}\""))
        .expect("joint in the URDF");
    let end = start + text[start..].find("</joint>").expect("joint closes");
    let block = text[start..end].replacen(from, to, 1);
    assert_ne!(block, text[start..end], "{joint}: '{from}' not found");
    format!("{}{}{}", &text[..start], block, &text[end..])
}

/// What to change in the A1-class URDF.
#[derive(Clone, Copy, Default)]
struct Changes {
    /// A new root link `base` whose axes are z forward, x left, y up (PyBullet's Laikago),
    /// fixed to the trunk.
    turn_base: bool,
    /// FR and RR ab/ad joints about −x (their limits are symmetric).
    reverse_right_abad: bool,
    /// The calf joints continuous.
    continuous_knees: bool,
    /// The thighs' inertia tensors all zero (mass and centre of mass kept).
    zero_thigh_inertia: bool,
    /// The FR leg written last, after RL.
    fr_last: bool,
}

const LEGS: [&str; 4] = ["FR", "FL", "RR", "RL"];

fn a1_variant(dir: &Path, c: Changes) -> PathBuf {
    let mut t = std::fs::read_to_string(asset("assets/a1_class.urdf")).unwrap();
    if c.fr_last {
        let (a, b) = (
            t.find("<!-- FR leg -->").unwrap(),
            t.find("<!-- FL leg -->").unwrap(),
        );
        let fr: String = t.drain(a..b).collect();
        let end = t.find("</robot>").unwrap();
        t.insert_str(end, &fr);
    }
    if c.turn_base {
        // The trunk in the base frame: trunk x (forward) along base z, y (left) along x,
        // z (up) along y.
        let q = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0);
        let (r, p, y) = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(q))
            .euler_angles();
        t = t.replacen(
            "<robot name=\"a1_class\">",
            &format!(
                "<robot name=\"a1_class\">\n  <link name=\"base\"/>\n  <joint name=\"base_to_trunk\" \
                 type=\"fixed\"><parent link=\"base\"/><child link=\"trunk\"/><origin xyz=\"0 0 0\" \
                 rpy=\"{r:?} {p:?} {y:?}\"/></joint>"
            ),
            1,
        );
    }
    for leg in LEGS {
        if c.reverse_right_abad && leg.ends_with('R') {
            t = in_joint(
                &t,
                &format!("{leg}_hip_joint"),
                "xyz=\"1 0 0\"",
                "xyz=\"-1 0 0\"",
            );
        }
        if c.continuous_knees {
            t = in_joint(
                &t,
                &format!("{leg}_calf_joint"),
                "type=\"revolute\"",
                "type=\"continuous\"",
            );
        }
        if c.zero_thigh_inertia {
            let link = format!("<link name=\"{leg}_thigh\">");
            let at = t.find(&link).unwrap();
            let from = at + t[at..].find("<inertia ").unwrap();
            let to = from + t[from..].find("/>").unwrap() + 2;
            t.replace_range(
                from..to,
                "<inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>",
            );
        }
    }
    let path = dir.join("robot.urdf");
    std::fs::write(&path, t).unwrap();
    path
}

/// `rhyloc robot init URDF --out DIR/NAME.toml --json`, parsed.
fn init(urdf: &Path, dir: &Path, name: &str) -> (PathBuf, serde_json::Value) {
    let out = dir.join(format!("{name}.toml"));
    let o = succeeds(&[
        "robot",
        "init",
        urdf.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    (
        out,
        serde_json::from_slice(&o.stdout).expect("init prints JSON"),
    )
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

/// The legs' kinematics and mass properties of two models agree to `tol`.
fn same_robot(a: &RobotModel, b: &RobotModel, tol: f64) {
    assert!((a.total_mass_kg() - b.total_mass_kg()).abs() < tol);
    let flat = |m: &[[f64; 3]; 3]| m.concat();
    assert!(close(
        &flat(&a.trunk.inertial.inertia),
        &flat(&b.trunk.inertial.inertia),
        tol
    ));
    assert!(close(&a.trunk.inertial.com_m, &b.trunk.inertial.com_m, tol));
    for (la, lb) in a.legs.iter().zip(&b.legs) {
        for (ja, jb) in la.joints.iter().zip(&lb.joints) {
            assert_eq!(ja.name, jb.name);
            assert!(
                close(&ja.origin.xyz_m, &jb.origin.xyz_m, tol),
                "{}",
                ja.name
            );
            assert!(
                close(&ja.origin.rpy_rad, &jb.origin.rpy_rad, tol),
                "{}",
                ja.name
            );
            assert!(
                close(&ja.axis, &jb.axis, tol),
                "{}: {:?} {:?}",
                ja.name,
                ja.axis,
                jb.axis
            );
            assert!(close(
                &[ja.lower_rad, ja.upper_rad],
                &[jb.lower_rad, jb.upper_rad],
                tol
            ));
        }
        for (ba, bb) in la.bodies.iter().zip(&lb.bodies) {
            assert!(close(
                &flat(&ba.inertial.inertia),
                &flat(&bb.inertial.inertia),
                tol
            ));
        }
        assert!(close(
            &la.foot.center_in_shank_m,
            &lb.foot.center_in_shank_m,
            tol
        ));
    }
}

#[test]
fn a_turned_base_and_reversed_joints_are_detected_and_give_the_bundled_robot() {
    let d = scratch("init_turned");
    let urdf = a1_variant(
        &d,
        Changes {
            turn_base: true,
            reverse_right_abad: true,
            ..Changes::default()
        },
    );
    let (profile, r) = init(&urdf, &d, "turned");
    assert_eq!(r["base_forward"], "+z");
    assert_eq!(r["base_up"], "+y");
    assert_eq!(r["forward_from_names"], true);
    assert_eq!(
        r["reversed_joints"],
        serde_json::json!(["FR_hip_joint", "RR_hip_joint"])
    );
    assert_eq!(r["check"]["stands"], true);
    let got = robot::load(Some(&profile), None).unwrap();
    let bundled = robot::load(Some(&asset("assets/robots/a1_class.toml")), None).unwrap();
    same_robot(&got, &bundled, 1e-9);
    // The legs in another order in the file: the same robot, legs by their corners.
    let dr = scratch("init_fr_last");
    let reordered = a1_variant(
        &dr,
        Changes {
            turn_base: true,
            fr_last: true,
            ..Changes::default()
        },
    );
    let (p_re, r_re) = init(&reordered, &dr, "reordered");
    same_robot(&robot::load(Some(&p_re), None).unwrap(), &bundled, 1e-9);
    // The same pose as init finds on the bundled URDF itself.
    let d0 = scratch("init_a1_plain");
    let (_, r0) = init(&asset("assets/a1_class.urdf"), &d0, "plain");
    assert_eq!(r0["base_forward"], "+x");
    assert_eq!(r0["reversed_joints"], serde_json::json!([]));
    let pose = |v: &serde_json::Value| -> Vec<f64> {
        v["pose_rad"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    assert!(
        close(&pose(&r), &pose(&r0), 1e-4),
        "{:?} {:?}",
        pose(&r),
        pose(&r0)
    );
    assert!(close(&pose(&r_re), &pose(&r0), 1e-4), "{:?}", pose(&r_re));
    // Each foot under its hip, the knee bent backwards (a negative calf angle on the A1).
    let q = pose(&r0);
    for l in 0..4 {
        assert!(q[3 * l + 2] < 0.0, "{q:?}");
    }
}

#[test]
fn continuous_knees_and_thighs_without_inertia_get_a_range_and_their_shapes_inertia() {
    let d = scratch("init_continuous");
    let urdf = a1_variant(
        &d,
        Changes {
            turn_base: true,
            continuous_knees: true,
            zero_thigh_inertia: true,
            ..Changes::default()
        },
    );
    let (profile, r) = init(&urdf, &d, "cont");
    let names = |k: &str| -> Vec<String> {
        r[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(
        names("continuous_joints"),
        [
            "FR_calf_joint",
            "FL_calf_joint",
            "RR_calf_joint",
            "RL_calf_joint"
        ]
    );
    assert_eq!(
        names("inertia_from_collision"),
        ["FR_thigh", "FL_thigh", "RR_thigh", "RL_thigh"]
    );
    assert_eq!(r["check"]["stands"], true);
    let text = std::fs::read_to_string(&profile).unwrap();
    assert!(
        text.contains("[joints.FR_calf_joint]") && text.contains("PROVISIONAL"),
        "{text}"
    );
    // The thigh's collision box, 0.034 × 0.0245 × 0.2 m, at the thigh's mass of 1.013 kg.
    let m = robot::load(Some(&profile), None).unwrap();
    let i = m.legs[0].bodies[1].inertial.inertia;
    let (a, b, c) = (0.034f64, 0.0245f64, 0.2f64);
    let want = [
        1.013 * (b * b + c * c) / 12.0,
        1.013 * (a * a + c * c) / 12.0,
        1.013 * (a * a + b * b) / 12.0,
    ];
    assert!(
        close(&[i[0][0], i[1][1], i[2][2]], &want, 1e-12),
        "{i:?} {want:?}"
    );
    // The simulator stands it too.
    let o = succeeds(&[
        "sim",
        "--robot",
        profile.to_str().unwrap(),
        "--seconds",
        "10",
        "--json",
    ]);
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["fell"], false);
    assert!(s["max_tilt_rad"].as_f64().unwrap() < 0.2, "{s}");
}

#[test]
fn init_on_the_bundled_mini_cheetah_stands_it_and_robot_check_agrees() {
    let d = scratch("init_mc");
    let (profile, r) = init(&asset("assets/mini_cheetah.urdf"), &d, "mc");
    assert_eq!(r["base_forward"], "+x");
    assert_eq!(r["base_up"], "+z");
    assert_eq!(r["reversed_joints"], serde_json::json!([]));
    let q: Vec<f64> = r["pose_rad"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    // The Mini Cheetah's hips and knees turn about −y: its backward knee is a positive angle.
    assert!(q[2] > 0.0 && q[1] < 0.0, "{q:?}");
    let o = succeeds(&["robot", "check", profile.to_str().unwrap(), "--json"]);
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(c["stands"], true);
    let again = fails(&[
        "robot",
        "init",
        "assets/mini_cheetah.urdf",
        "--out",
        profile.to_str().unwrap(),
    ]);
    assert!(
        again.contains("--out") && again.contains("--force"),
        "{again}"
    );
}

/// Bad input to `robot init` ends in one line naming the file: a missing or malformed
/// URDF, a URDF that is not a quadruped of 3-joint legs, an output folder that does not exist.
#[test]
fn robot_init_refuses_bad_input_in_one_line() {
    let d = scratch("init_bad");
    let out = d.join("p.toml");
    let out = out.to_str().unwrap();
    let e = fails(&["robot", "init", "no/such.urdf", "--out", out]);
    assert!(e.contains("no/such.urdf: cannot read URDF"), "{e}");
    let garbage = d.join("garbage.urdf");
    std::fs::write(&garbage, "not xml").unwrap();
    let e = fails(&["robot", "init", garbage.to_str().unwrap(), "--out", out]);
    assert!(e.contains("garbage.urdf: not a valid URDF"), "{e}");
    let text = std::fs::read_to_string(asset("assets/a1_class.urdf")).unwrap();
    let three = d.join("three.urdf");
    let t = in_joint(&text, "RL_hip_joint", "type=\"revolute\"", "type=\"fixed\"");
    std::fs::write(&three, t).unwrap();
    let e = fails(&["robot", "init", three.to_str().unwrap(), "--out", out]);
    assert!(
        e.contains("three.urdf") && e.contains("expected 3 (ab/ad, hip, knee)"),
        "{e}"
    );
    let nowhere = d.join("no/dir/p.toml");
    let a1 = asset("assets/a1_class.urdf");
    let e = fails(&[
        "robot",
        "init",
        a1.to_str().unwrap(),
        "--out",
        nowhere.to_str().unwrap(),
    ]);
    assert!(
        e.contains("no/dir/p.toml") && e.contains("cannot create"),
        "{e}"
    );
    // No profile is left behind by a refused init.
    assert!(!d.join("p.toml").exists());
}
