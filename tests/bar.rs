//! The policy training keeps: a bar measurement that meets the whole bar goes on to the
//! hills on more seeds and, passing those, keeps the policy byte for byte with the full
//! measurement beside it; one that fails either keeps nothing new; a run resumed from
//! before the kept policy drops it, and from after it keeps it.

use rhyloc::bar::{BAR_POLICY_FILE, BAR_POLICY_ROW_FILE, BarRow, CURVE_FILE, CurveWriter};

/// A measurement that meets every criterion, on 22 hills episodes.
fn passing(iteration: usize) -> BarRow {
    BarRow {
        iteration,
        env_steps: iteration as u64 * 8192,
        wall_s: iteration as f64,
        e_vx: 0.05,
        e_wz: 0.12,
        flat_falls: 0,
        trot_score: 0.9,
        verdict: rhyloc::eval::gait::Verdict::Success,
        hills_episodes: 22,
        hills_falls: 0,
        deploy_speed_mps: 1.0,
        deploy_est_err_mps: 0.05,
        deploy_est_err_no_rg_mps: 0.7,
        deploy_fell: false,
        tracking_ok: true,
        gait_ok: true,
        hills_ok: true,
        deploy_ok: true,
        all_ok: true,
    }
}

#[test]
fn a_policy_meeting_the_full_bar_is_kept_and_a_resume_from_before_it_drops_it() {
    let dir = std::env::temp_dir().join(format!("rhyloc-bar-kept-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let policy =
        rhyloc::policy::Policy::load(&root.join("assets/policies/rhy_inc.safetensors")).unwrap();
    let model = rhyloc::robot::load(None, None).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let curve = || -> Vec<usize> {
        let rows: Vec<BarRow> = rhyloc::files::read_csv(&dir.join(CURVE_FILE), "curve").unwrap();
        rows.iter().map(|r| r.iteration).collect()
    };
    let kept = || rhyloc::bar::read_kept_row(&dir.join(BAR_POLICY_ROW_FILE)).unwrap();

    let w = CurveWriter::new(&dir, 60.0);
    // Passing, and no falls on the other 198 hills episodes: kept.
    w.record(&policy, passing(10), || (198, 0)).unwrap();
    let k = kept();
    assert_eq!((k.iteration, k.hills_episodes, k.hills_falls), (10, 220, 0));
    assert!(k.all_ok && k.hills_ok);
    assert_eq!(
        std::fs::read(dir.join(BAR_POLICY_FILE)).unwrap(),
        policy.to_bytes().unwrap()
    );
    // Passing on 22 episodes, one fall in the other 198: the earlier policy stays.
    w.record(&policy, passing(20), || (198, 1)).unwrap();
    assert_eq!(kept().iteration, 10);
    // Failing the tracking: the full check is not run.
    let mut slow = passing(30);
    slow.e_vx = 0.09;
    slow.tracking_ok = false;
    slow.all_ok = false;
    w.record(&policy, slow, || panic!("no full check of a failing row"))
        .unwrap();
    assert_eq!(kept().iteration, 10);
    // A later pass replaces it.
    w.record(&policy, passing(40), || (198, 0)).unwrap();
    assert_eq!(kept().iteration, 40);
    assert_eq!(curve(), [10, 20, 30, 40]);

    // Resumed from checkpoint 45 (its first iteration 46), the next measurement at 60 s of
    // wall time, so none now: everything stays.
    let mut r = CurveWriter::new(&dir, 60.0);
    r.after_iteration(&policy, &model, &pool, (46, 46 * 8192, 45.0))
        .unwrap();
    assert_eq!(curve(), [10, 20, 30, 40]);
    assert_eq!(kept().iteration, 40);
    // Resumed from checkpoint 25: rows 30 and 40 and the policy kept at 40 go.
    let mut r = CurveWriter::new(&dir, 60.0);
    r.after_iteration(&policy, &model, &pool, (26, 26 * 8192, 25.0))
        .unwrap();
    assert_eq!(curve(), [10, 20]);
    assert!(!dir.join(BAR_POLICY_FILE).exists());
    assert!(!dir.join(BAR_POLICY_ROW_FILE).exists());
    std::fs::remove_dir_all(&dir).ok();
}
