//! Golden trajectories: the same requests and seeds give bit-identical joint
//! trajectories (and forward-kinematics counts) across refactors, for every algorithm, a
//! URDF robot and a workspace that cuts the path, under the paper's constant time law.
//!
//! The hashes were recorded on `main` at 3daa377, before the restructuring of issue 13,
//! which left every one of them unchanged. Issue 14 (the constant law keeps the paper's
//! box; only rest-to-rest plans get the acceleration box) changed none of the counts and
//! none of the KUKA BAS or DLS trajectories. It re-recorded the hashes of the other
//! 15 entries, for one reason: the velocity box is now exact in floating point (issue
//! 15), its ends moved inwards by an ulp wherever `θ ± Ts·limit` rounded outwards. The
//! trajectories move by ulps and what follows from them (the five-link BAS plan by at
//! most 2.6e-10 rad); every evaluation and flagged count is as before, and the
//! evaluation-budget and precision rows of `compare --runs 10` on the KUKA case print the
//! same figures (of the sweeps only `c1=25`, which fails every run, moves in the third
//! digit).
//!
//! The three `ws` flagged counts rose (20, 20, 35 to 52, 51, 38) when samples began to
//! be flagged by the error band itself (issue 16): a sample the accept rule took because
//! it beat the previous one, but outside the band, now counts. Their hashes are unchanged.
//!
//! Issue 19 lowered every evaluation count by exactly one per step (150 for the paper's
//! cases, 300 for the SCARA's): a search that starts at the sample before prices it
//! from that sample's tip, already known, instead of evaluating it again. No hash moved.
//!
//! Issue 19 then made `"directions": "task"` BAS's default. The entries recorded with
//! the paper's joint-space directions now name them (`"directions": "joint"`) and keep
//! their hashes; the two `task` entries are what a request that names none now gets.
//!
//! Issue 19 then had DLS evaluate each trial with its Jacobian (whose walk along the
//! chain gives the position too) and start from the Jacobian at the prediction: its
//! counts fell to 435, 427, 601 and 563 (from 719, 703, 901, 804), one evaluation per
//! iteration instead of two. No hash moved.
//!
//! Issue 19 then let the solvers whose steps lie in the task directions (DLS, and BAS
//! with `task` directions) start from a second-order prediction (three quarters of the
//! second difference added to the first-order one) wherever it would have predicted the
//! sample before better: their six entries moved (DLS to 303, 314, 601 and 482
//! evaluations from 435, 427, 601 and 563; `task` BAS to 5,595 and 4,875 from 7,387 and
//! 7,403), with no more flagged samples. The paper's joint-space draws and the
//! population methods keep the first-order prediction and their hashes.
//!
//! A change that alters any hash changes what the planner computes and must say so.

use crate::support::requests::{example, run};
use serde_json::{Value, json};

/// FNV-1a 64 over the bits of every joint value of every sample, in order.
fn joint_hash(traj: &basplan::Trajectory) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for k in 0..traj.len() {
        for q in traj.joints(k) {
            for b in q.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// (request file, solver, joint hash, FK evaluations, flagged samples). `ws` is the
/// paper's KUKA case with a workspace box that cuts the circle's top.
const GOLDEN: &[(&str, &str, u64, u64, u64)] = &[
    // BAS's directions drawn in the task space (issue 19's option, now the default).
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"bas","directions":"task","seed":7}"#,
        0x9dceda380dccaa3b,
        5595,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"bas","directions":"task","seed":7}"#,
        0xc4da46346b304813,
        4875,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"bas","directions":"joint","seed":7}"#,
        0xb77d7f2fb6cfad90,
        33477,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"bas","directions":"joint","predict":false,"seed":7}"#,
        0x063cb0d8432f35f5,
        70384,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"dls","seed":7}"#,
        0x7153b8c43888a6c6,
        303,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"ga","error_band":0.001,"seed":7}"#,
        0xba6b8ebae73b866e,
        45839,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"pso","error_band":0.001,"seed":7}"#,
        0x86cbb41d04f5c1b5,
        48199,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"firefly","error_band":0.001,"seed":7}"#,
        0x1b240598262cfd28,
        64599,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"qpso","error_band":0.001,"seed":7}"#,
        0xbc1a89bf91f98e22,
        55199,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"bas","directions":"joint","seed":7}"#,
        0xace2e821764bed54,
        19557,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"bas","directions":"joint","predict":false,"seed":7}"#,
        0xab87ef78feb5a237,
        37408,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"dls","seed":7}"#,
        0x92080cf8447eec95,
        314,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"ga","error_band":0.001,"seed":7}"#,
        0x5a5eef350f38a8f9,
        67979,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"pso","error_band":0.001,"seed":7}"#,
        0x02a078623bc401ab,
        81599,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"firefly","error_band":0.001,"seed":7}"#,
        0x5a6bcad289434a09,
        203599,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"qpso","error_band":0.001,"seed":7}"#,
        0xf0a4977417fb35a7,
        75599,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"bas","directions":"joint","seed":7}"#,
        0x143092b5485d5b1a,
        16907,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"bas","directions":"joint","predict":false,"seed":7}"#,
        0xf8cfcf45979417d8,
        66320,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"dls","seed":7}"#,
        0x583d32eca1395d7f,
        601,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"ga","error_band":0.001,"seed":7}"#,
        0xaab5593cc175e8a1,
        59999,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"pso","error_band":0.001,"seed":7}"#,
        0x8d5b1a886bb7c8ae,
        65999,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"firefly","error_band":0.001,"seed":7}"#,
        0xff5048fcaaf13113,
        65999,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"qpso","error_band":0.001,"seed":7}"#,
        0x258e8c9df483e806,
        65999,
        0,
    ),
    (
        "ws",
        r#"{"algorithm":"bas","directions":"joint","seed":7}"#,
        0xa016d2a375ce0556,
        344709,
        52,
    ),
    (
        "ws",
        r#"{"algorithm":"bas","directions":"joint","predict":false,"seed":7}"#,
        0x2275fe1482b4ec34,
        349664,
        51,
    ),
    (
        "ws",
        r#"{"algorithm":"dls","seed":7}"#,
        0xaccbfb582460a80d,
        482,
        38,
    ),
];

fn request(file: &str, solver: &str) -> Value {
    let mut req = if file == "ws" {
        let mut r = example("paper-case2-iiwa7.json");
        r["workspace"] = json!({ "min": [-1.0, -1.0, 0.0], "max": [1.0, 0.37, 2.0] });
        r
    } else {
        example(file)
    };
    req["solver"] = serde_json::from_str(solver).expect("solver JSON");
    // The paper's time law, under which the targets are the ones recorded at 3daa377.
    req["timing"] = json!({ "law": "constant" });
    req
}

#[test]
fn the_same_requests_and_seeds_give_the_recorded_trajectories() {
    let mut differ = Vec::new();
    for &(file, solver, hash, evaluations, flagged) in GOLDEN {
        let traj = run(&request(file, solver));
        let got = (
            joint_hash(&traj),
            traj.summary().fk_evaluations,
            traj.summary().flagged_samples,
        );
        if got != (hash, evaluations, flagged) {
            differ.push(format!(
                "{file} {solver}: got {:#018x}, {} evaluations, {} flagged",
                got.0, got.1, got.2
            ));
        }
    }
    assert!(differ.is_empty(), "{}", differ.join("\n"));
}
