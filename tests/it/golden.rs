//! Golden trajectories: the same requests and seeds give bit-identical joint
//! trajectories (and forward-kinematics counts) across refactors, for every algorithm, a
//! URDF robot and a workspace that cuts the path. The hashes were recorded on `main` at
//! 3daa377, before the restructuring of issue 13; a change that alters any of them
//! changes what the planner computes and must say so.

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
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"bas","seed":7}"#,
        0x9a12684f6fbc8fce,
        33627,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"bas","predict":false,"seed":7}"#,
        0xed436758e068a56e,
        70534,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"dls","seed":7}"#,
        0x888cf7370958d5d4,
        869,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"ga","error_band":0.001,"seed":7}"#,
        0xbb9ad6693360e116,
        45989,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"pso","error_band":0.001,"seed":7}"#,
        0x45bafd12f7d44a6c,
        48349,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"firefly","error_band":0.001,"seed":7}"#,
        0xceb61b813c6806f7,
        64749,
        0,
    ),
    (
        "paper-case1-five-link.json",
        r#"{"algorithm":"qpso","error_band":0.001,"seed":7}"#,
        0xc89312f3a93dc08f,
        55349,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"bas","seed":7}"#,
        0xace2e821764bed54,
        19707,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"bas","predict":false,"seed":7}"#,
        0xab87ef78feb5a237,
        37558,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"dls","seed":7}"#,
        0x7425931247455a49,
        853,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"ga","error_band":0.001,"seed":7}"#,
        0x18c8d383d732e718,
        68129,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"pso","error_band":0.001,"seed":7}"#,
        0x026d86dbc0e7d773,
        81749,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"firefly","error_band":0.001,"seed":7}"#,
        0x6ef41ebd367c95e3,
        203749,
        0,
    ),
    (
        "paper-case2-iiwa7.json",
        r#"{"algorithm":"qpso","error_band":0.001,"seed":7}"#,
        0xc88e35874b19c8de,
        75749,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"bas","seed":7}"#,
        0x143092b5485d5b1a,
        17207,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"bas","predict":false,"seed":7}"#,
        0xa3b2e82e0722096a,
        66620,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"dls","seed":7}"#,
        0x46c9f08f11749ba1,
        1201,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"ga","error_band":0.001,"seed":7}"#,
        0xddb30fac8850ee98,
        60299,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"pso","error_band":0.001,"seed":7}"#,
        0xbe387ed910e75d17,
        66299,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"firefly","error_band":0.001,"seed":7}"#,
        0xfed680d5b69dda40,
        66299,
        0,
    ),
    (
        "urdf-scara-lift.json",
        r#"{"algorithm":"qpso","error_band":0.001,"seed":7}"#,
        0xd95109b3edbf0d1c,
        66299,
        0,
    ),
    (
        "ws",
        r#"{"algorithm":"bas","seed":7}"#,
        0xa016d2a375ce0556,
        344859,
        20,
    ),
    (
        "ws",
        r#"{"algorithm":"bas","predict":false,"seed":7}"#,
        0x2275fe1482b4ec34,
        349814,
        20,
    ),
    (
        "ws",
        r#"{"algorithm":"dls","seed":7}"#,
        0x45896bc5ededc13d,
        954,
        35,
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
