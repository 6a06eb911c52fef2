//! The paper's two cases (NOTES.md, "Experiments to reproduce"), over several seeds:
//! the steady-state error the paper reports, and no step of any plan breaking a limit.

mod common;
use common::*;
use serde_json::json;

const SEEDS: [u64; 6] = [1, 2, 3, 42, 1234, 987_654_321];

/// Plans `file` with BAS for every seed and holds the steady-state error to `bound`.
fn assert_case_over_seeds(file: &str, bound: f64) {
    let req = example(file);
    for seed in SEEDS {
        let req = with_solver(&req, json!({ "algorithm": "bas", "seed": seed }));
        let traj = run(&req);
        assert_eq!(traj.len(), 151);
        assert_within_limits(&req, &traj);
        let ss = &traj.summary().steady_state;
        assert!(
            ss.max_error <= bound,
            "{file} seed {seed}: steady-state max error {}",
            ss.max_error
        );
        assert_eq!(traj.summary().flagged_samples, 0, "{file} seed {seed}");
    }
}

#[test]
fn case1_five_link_planar_reaches_2e_5_within_limits() {
    assert_case_over_seeds("paper-case1-five-link.json", 2e-5);
}

#[test]
fn case2_iiwa7_reaches_1e_5_within_limits() {
    assert_case_over_seeds("paper-case2-iiwa7.json", 1e-5);
}

#[test]
fn plain_algorithm_1_without_prediction_also_meets_the_band() {
    for file in ["paper-case1-five-link.json", "paper-case2-iiwa7.json"] {
        let req = example(file);
        for seed in [7, 8, 9] {
            let req = with_solver(
                &req,
                json!({ "algorithm": "bas", "seed": seed, "predict": false }),
            );
            let traj = run(&req);
            assert_within_limits(&req, &traj);
            let ss = &traj.summary().steady_state;
            assert!(ss.max_error <= 2e-5, "{file} seed {seed}: {}", ss.max_error);
        }
    }
}

#[test]
fn dls_baseline_tracks_both_cases_smoothly() {
    for file in ["paper-case1-five-link.json", "paper-case2-iiwa7.json"] {
        let req = with_solver(&example(file), json!({ "algorithm": "dls" }));
        let traj = run(&req);
        assert_within_limits(&req, &traj);
        assert!(traj.summary().steady_state.max_error <= 1e-5, "{file}");
    }
    let req = with_solver(
        &example("paper-case2-iiwa7.json"),
        json!({ "algorithm": "dls" }),
    );
    let s = run(&req).summary().clone();
    // The reference figures for a minimum-norm DLS on this case.
    assert!(
        s.max_joint_step <= 0.011,
        "max joint step {}",
        s.max_joint_step
    );
    assert!(
        s.rms_joint_acceleration <= 0.006,
        "rms acceleration {}",
        s.rms_joint_acceleration
    );
}

#[test]
fn case1_from_the_home_pose_converges_then_tracks() {
    // Start away from the circle: the transient must stay inside the limits, and the
    // error must settle by the steady-state window.
    let mut req = example("paper-case1-five-link.json");
    req.as_object_mut()
        .expect("object")
        .remove("initial_joints");
    let traj = run(&req);
    assert_within_limits(&req, &traj);
    assert!(traj.error(0) > 0.1, "home is off the circle");
    assert!(traj.summary().steady_state.max_error <= 2e-5);
}
