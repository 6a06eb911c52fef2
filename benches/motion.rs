//! What executable motion costs, in one process (`cargo bench --bench motion`):
//!
//! 1. **Plan time with and without the new box.** The same requests planned under the
//!    paper's constant law (the paper's box R(·) alone) and under the default
//!    rest-to-rest law (R(·) with acceleration, jerk and braking bounds, task-direction
//!    search, least change from the prediction), alternating, `BENCH_ROUNDS` (default
//!    15) rounds of 5 seeds: medians of the whole plan's wall time and of its solve and
//!    motion parts, and the ratio rest-to-rest / constant.
//! 2. **Cost per 1 ms setpoint.** Every setpoint of a stored plan at 1 ms (the motion
//!    sampled and checked by the last check, as a stream computes them) against the
//!    baseline of encoding the same setpoints as NDJSON lines, which every stream pays
//!    anyway: ns per setpoint of each and their ratio.

use basplan::setpoints::{Cursor, Grid, Guard, Setpoint};
use basplan::{Limits, PlanRequest, RobotLibrary, Task, Trajectory};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn example(name: &str) -> serde_json::Value {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).expect("example")).expect("JSON")
}

fn task(request: &serde_json::Value) -> Task {
    let lib = RobotLibrary::built_in().expect("built-in robots");
    PlanRequest::from_value(request)
        .expect("parses")
        .validate(&lib, &Limits::default())
        .expect("validates")
}

fn plan(t: &Task) -> Trajectory {
    basplan::plan(t, &AtomicBool::new(false)).expect("plan")
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// Medians (ms) of whole plan, solve and motion over the runs.
#[derive(Default)]
struct Times {
    whole: Vec<f64>,
    solve: Vec<f64>,
    motion: Vec<f64>,
}

impl Times {
    fn add(&mut self, t: &Task) {
        let started = Instant::now();
        let traj = plan(t);
        self.whole.push(started.elapsed().as_secs_f64() * 1e3);
        self.solve.push(traj.summary().solve_ms);
        self.motion.push(traj.summary().motion_ms);
    }
    fn medians(self) -> (f64, f64, f64) {
        (median(self.whole), median(self.solve), median(self.motion))
    }
}

fn box_report(name: &str, rounds: u64) {
    let mut constant = example(name);
    constant["timing"] = serde_json::json!({ "law": "constant" });
    let mut rest = example(name);
    rest["timing"] = serde_json::json!({ "law": "rest_to_rest" });
    let (tc, tr) = (task(&constant), task(&rest));
    let (mut c, mut r) = (Times::default(), Times::default());
    for round in 0..rounds {
        for seed in 0..5 {
            c.add(&tc.with_seed(round * 5 + seed));
            r.add(&tr.with_seed(round * 5 + seed));
        }
    }
    let ((cw, cs, cm), (rw, rs, rm)) = (c.medians(), r.medians());
    println!("== {name}: {} runs each, alternating ==", rounds * 5);
    println!("constant law (paper box):    plan {cw:.3} ms = solve {cs:.3} + motion {cm:.3}");
    println!("rest to rest (the new box):  plan {rw:.3} ms = solve {rs:.3} + motion {rm:.3}");
    println!(
        "ratio rest-to-rest / constant: plan {:.2}x, solve {:.2}x, motion {:.2}x",
        rw / cw,
        rs / cs,
        rm / cm
    );
}

/// Every setpoint of `traj` at `interval`, as a stream computes them.
fn setpoints(traj: &Trajectory, interval: f64) -> Vec<Setpoint> {
    let spec = traj.motion();
    let mut cursor = Cursor::new(
        Grid::new(spec, interval),
        Guard::new(spec.clone(), traj.joint_names()),
        None,
    );
    let mut out = Vec::new();
    while !cursor.is_done() {
        out.push(cursor.advance(traj).expect("checked"));
    }
    out
}

fn setpoint_report(name: &str, rounds: usize) {
    let traj = plan(&task(&example(name)));
    let (mut compute, mut encode) = (Vec::new(), Vec::new());
    let mut count = 0;
    for _ in 0..rounds {
        let started = Instant::now();
        let sps = setpoints(&traj, 0.001);
        compute.push(started.elapsed().as_secs_f64() * 1e9 / sps.len() as f64);
        let started = Instant::now();
        let mut out = Vec::with_capacity(sps.len() * 200);
        for sp in &sps {
            serde_json::to_writer(&mut out, sp).expect("JSON");
            out.push(b'\n');
        }
        encode.push(started.elapsed().as_secs_f64() * 1e9 / sps.len() as f64);
        std::hint::black_box(out);
        count = sps.len();
    }
    let (c, e) = (median(compute), median(encode));
    println!("== {name}: {count} setpoints at 1 ms, {rounds} rounds ==");
    println!(
        "computing and checking a setpoint: {c:.0} ns; encoding it as an NDJSON line (baseline): {e:.0} ns; ratio {:.2}",
        c / e
    );
}

fn main() {
    let rounds = std::env::var("BENCH_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15);
    box_report("paper-case2-iiwa7.json", rounds);
    box_report("iiwa7-line-4ms.json", rounds.div_ceil(3));
    setpoint_report("paper-case2-iiwa7.json", 9);
    setpoint_report("iiwa7-line-4ms.json", 9);
}
