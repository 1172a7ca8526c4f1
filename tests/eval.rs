//! Evaluation: the gait classifier on constructed contact sequences, and the figure files.

use rhyloc::eval::gait::{Motion, NO_GAIT_PROGRESS_MIN, Pattern, Verdict, classify};

/// A base that walks at the commanded 1 m/s without falling.
const WALKING: Motion = Motion {
    fell: false,
    mean_vx_mps: 1.0,
    command_vx_mps: 1.0,
};

/// `steps` samples of a gait where leg l is down while (t / period + offset[l]) mod 1 < duty[l];
/// lifted feet rise to `lift[l]` metres.
fn gait(offset: [f64; 4], duty: [f64; 4], lift: [f32; 4]) -> (Vec<[bool; 4]>, Vec<[f32; 4]>) {
    let (steps, period) = (400, 40.0);
    let mut c = Vec::new();
    let mut h = Vec::new();
    for t in 0..steps {
        let down: [bool; 4] =
            std::array::from_fn(|l| ((t as f64 / period + offset[l]) % 1.0) < duty[l]);
        c.push(down);
        h.push(std::array::from_fn(|l| if down[l] { 0.0 } else { lift[l] }));
    }
    (c, h)
}

#[test]
fn a_trot_is_a_success() {
    let (c, h) = gait([0.0, 0.5, 0.5, 0.0], [0.5; 4], [0.06; 4]);
    let r = classify(&c, &h, &WALKING);
    assert_eq!(r.verdict, Verdict::Success, "{r:?}");
    assert!(
        r.legs
            .iter()
            .all(|l| (l.duty_factor - 0.5).abs() < 0.01 && l.touchdowns >= 9)
    );
    assert!((r.legs[0].swing_clearance_m - 0.06).abs() < 1e-6);
}

#[test]
fn footfall_patterns_are_named_from_pair_agreement() {
    let cases = [
        ([0.0, 0.5, 0.5, 0.0], "trot"),
        ([0.0, 0.5, 0.0, 0.5], "pace"),
        ([0.0, 0.0, 0.5, 0.5], "bound"),
        ([0.0, 0.0, 0.0, 0.0], "pronk or stand"),
        ([0.0, 0.25, 0.5, 0.75], "mixed"),
    ];
    for (offset, name) in cases {
        let (c, h) = gait(offset, [0.5; 4], [0.06; 4]);
        let r = classify(&c, &h, &WALKING);
        assert_eq!(r.pattern.name(), name, "{offset:?}: {:?}", r.pairs);
    }
    let (c, h) = gait([0.0, 0.5, 0.5, 0.0], [0.5; 4], [0.06; 4]);
    let p = classify(&c, &h, &WALKING).pairs;
    assert_eq!((p.diagonal, p.lateral, p.same_side), (1.0, 0.0, 0.0));
}

/// The names the tables print are the spellings serde writes and reads back, so a verdict
/// or pattern in gait.json, bar_curve.csv or a kept sweep verdict round-trips.
#[test]
fn verdict_and_pattern_names_are_their_serde_spellings() {
    for v in Verdict::ALL {
        let json = serde_json::to_string(&v).unwrap();
        assert_eq!(json, format!("\"{}\"", v.name()));
        assert_eq!(serde_json::from_str::<Verdict>(&json).unwrap(), v);
    }
    for p in Pattern::ALL {
        let json = serde_json::to_string(&p).unwrap();
        assert_eq!(json, format!("\"{}\"", p.name()));
        assert_eq!(serde_json::from_str::<Pattern>(&json).unwrap(), p);
    }
    // Old files' spellings read as before.
    let old: Vec<Verdict> =
        serde_json::from_str(r#"["success", "failure_dragging", "no_gait"]"#).unwrap();
    assert_eq!(
        old,
        [Verdict::Success, Verdict::FailureDragging, Verdict::NoGait]
    );
    assert!(serde_json::from_str::<Pattern>("\"pronk\"").is_err());
}

#[test]
fn a_leg_that_never_leaves_the_ground_is_dragging() {
    // RL always down.
    let (c, h) = gait([0.0, 0.5, 0.5, 0.0], [0.5, 0.5, 0.5, 1.0], [0.06; 4]);
    let r = classify(&c, &h, &WALKING);
    assert_eq!(
        (r.verdict, r.leg),
        (Verdict::FailureDragging, Some("RL")),
        "{r:?}"
    );
    // FR lifts but scuffs: out of contact, never 1 cm up.
    let (c, h) = gait([0.0, 0.5, 0.5, 0.0], [0.5; 4], [0.004, 0.06, 0.06, 0.06]);
    let r = classify(&c, &h, &WALKING);
    assert_eq!(
        (r.verdict, r.leg),
        (Verdict::FailureDragging, Some("FR")),
        "{r:?}"
    );
}

#[test]
fn a_robot_that_falls_stands_or_stalls_has_no_gait() {
    let (trot_c, trot_h) = gait([0.0, 0.5, 0.5, 0.0], [0.5; 4], [0.06; 4]);
    // A clean trot, but the robot fell: no gait, whatever the legs did.
    let fell = Motion {
        fell: true,
        ..WALKING
    };
    let r = classify(&trot_c, &trot_h, &fell);
    assert_eq!((r.verdict, r.leg), (Verdict::NoGait, None), "{r:?}");
    // All four feet down the whole time: it stands (not four dragging legs).
    let (c, h) = gait([0.0; 4], [1.0; 4], [0.06; 4]);
    let r = classify(&c, &h, &WALKING);
    assert_eq!((r.verdict, r.leg), (Verdict::NoGait, None), "{r:?}");
    // A trot in place: the legs step, the base moves 5 % of the command.
    let stalled = Motion {
        mean_vx_mps: 0.05,
        ..WALKING
    };
    assert_eq!(
        classify(&trot_c, &trot_h, &stalled).verdict,
        Verdict::NoGait
    );
    // Just above the progress threshold it walks.
    let slow = Motion {
        mean_vx_mps: NO_GAIT_PROGRESS_MIN + 0.01,
        ..WALKING
    };
    assert_eq!(classify(&trot_c, &trot_h, &slow).verdict, Verdict::Success);
    // One leg dragging while the robot does not move is still the paper's Failure I.
    let (c, h) = gait([0.0, 0.5, 0.5, 0.0], [0.5, 0.5, 0.5, 1.0], [0.06; 4]);
    let r = classify(&c, &h, &stalled);
    assert_eq!((r.verdict, r.leg), (Verdict::FailureDragging, Some("RL")));
}

#[test]
fn a_leg_that_never_touches_down_is_hanging() {
    // FL never down.
    let (c, h) = gait([0.0, 0.5, 0.5, 0.0], [0.6, 0.0, 0.6, 0.6], [0.06; 4]);
    let r = classify(&c, &h, &WALKING);
    assert_eq!(
        (r.verdict, r.leg),
        (Verdict::FailureHanging, Some("FL")),
        "{r:?}"
    );
    assert_eq!(r.legs[1].duty_factor, 0.0);
    assert_eq!(r.legs[1].touchdowns, 0);
}

#[test]
fn stance_quality_measures_slide_in_contact_and_rg_agreement() {
    use rhyloc::eval::gait::stance_quality;
    // A trot; the rear-left foot slides at 0.5 m/s whenever it is down, the others stand.
    let (c, _) = gait([0.0, 0.5, 0.5, 0.0], [0.5; 4], [0.06; 4]);
    let speed: Vec<[f32; 4]> = c
        .iter()
        .map(|d| {
            std::array::from_fn(|l| {
                if l == 3 && d[l] {
                    0.5
                } else if d[l] {
                    0.0
                } else {
                    2.0
                }
            })
        })
        .collect();
    // RG phases in step with the contacts for three legs; the front-right RG runs
    // half a cycle late, so it disagrees all the time.
    let phase: Vec<[f32; 4]> = c
        .iter()
        .map(|d| {
            std::array::from_fn(|l| {
                let stance = if l == 0 { !d[l] } else { d[l] };
                if stance { 1.0 } else { 4.0 }
            })
        })
        .collect();
    let s = stance_quality(&c, &speed, &phase);
    assert_eq!(s[3].slip_mps, 0.5);
    assert_eq!(s[1].slip_mps, 0.0, "swing speed does not count");
    assert_eq!(s[0].rg_agreement, Some(0.0));
    assert_eq!(s[2].rg_agreement, Some(1.0));
    assert_eq!(
        stance_quality(&c, &speed, &[])[0].rg_agreement,
        None,
        "no RG"
    );
}

/// The shipped policy trots at 1 m/s (trot_score ≥ 0.8) and follows the command.
#[test]
fn the_shipped_policy_trots_at_1_mps() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let policy =
        rhyloc::policy::Policy::load(&root.join("assets/policies/rhy_inc.safetensors")).unwrap();
    let model = rhyloc::robot::urdf::load(&rhyloc::default_urdf_path()).unwrap();
    let setup = rhyloc::eval::EvalSetup {
        terrain: rhyloc::config::TerrainKind::Flat,
        pushes: false,
        episode_s: 10.0,
        score_from_s: 1.0,
        seed: rhyloc::eval::protocol::EVAL_SEED,
    };
    let r = rhyloc::eval::run_episode(&policy, &model, &setup, [1.0, 0.0, 0.0], 2);
    assert!(!r.fell, "{r:?}");
    assert!(r.e_vx < 0.15, "{r:?}");
    assert!(r.trot_score >= 0.8, "{r:?}");
}
