//! Benchmarks behind the README's figures (`cargo bench --bench planner`):
//!
//! * criterion: position forward kinematics of the 7-joint iiwa, and whole plans of the
//!   paper's KUKA case with BAS (1e-5 m band) and with the DLS baseline;
//! * a side-by-side report from one process: BAS and DLS medians over the same runs,
//!   their ratio and both steady-state errors;
//! * peak heap while planning 25,000 to 100,000 samples, from a counting allocator, to
//!   show memory grows linearly with the sample count;
//! * the cost of a URDF robot: the iiwa 7 imported from `tests/data/kuka-iiwa7-r800.urdf`
//!   (a general serial chain) against the same arm's standard-DH built-in, per forward
//!   kinematics call and per whole plan, alternating in one process;
//! * the references (`support/reference.rs`) on the same circle, alternating with basplan
//!   over 31 rounds: the `k` crate's Jacobian IK, a minimal DLS, and forward kinematics
//!   of a minimal chain of 3×3 rotations and of `k`, with each ratio. basplan's times
//!   there are its plans' own `solve_ms`: the IK work the references do, without the
//!   executable-motion stage they do not have. Each DLS runs twice in a row per round
//!   right after one of `k`'s solves, the first time cold, the second warm;
//! * BAS and DLS holding the flange's orientation on the same circle, against `k` with
//!   the full pose constrained;
//! * the same circle for 400 s with each redundancy objective: band, limit margin,
//!   lap-to-lap repeat, joint travel.

#![allow(unsafe_code)] // the counting allocator below must implement GlobalAlloc

#[path = "support/reference.rs"]
mod reference;

use basplan::{Limits, PlanRequest, RobotLibrary, Task};
use criterion::{Criterion, criterion_group, criterion_main};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// Wraps the system allocator and records the live and the peak heap size.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to `System`; only counters are added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn task(edit: impl FnOnce(&mut serde_json::Value)) -> Task {
    let path = format!(
        "{}/examples/paper-case2-iiwa7.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("example")).expect("json");
    edit(&mut v);
    let lib = RobotLibrary::built_in().expect("built-in robots");
    PlanRequest::from_value(&v)
        .expect("parses")
        .validate(&lib, &Limits::default())
        .expect("validates")
}

/// BAS with the paper's directions (`"joint"`), as every earlier run of this bench that
/// the README quotes; the default, `"task"`, has its own row in the references.
fn bas_task() -> Task {
    task(
        |v| v["solver"] = serde_json::json!({ "algorithm": "bas", "seed": 1, "error_band": 1e-5, "directions": "joint" }),
    )
}

fn dls_task() -> Task {
    task(|v| v["solver"] = serde_json::json!({ "algorithm": "dls", "seed": 1 }))
}

fn plan(t: &Task) -> basplan::Trajectory {
    basplan::plan(t, &AtomicBool::new(false)).expect("plan")
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// BAS against DLS on the same case in one process: median wall time over seeds.
fn side_by_side_report() {
    let (bas, dls) = (bas_task(), dls_task());
    let runs = 51;
    let (mut tb, mut td, mut eb, mut ed, mut evals) = (vec![], vec![], vec![], vec![], vec![]);
    for seed in 0..runs {
        let t = bas.with_seed(seed);
        let start = Instant::now();
        let r = plan(&t);
        tb.push(start.elapsed().as_secs_f64() * 1e3);
        eb.push(r.summary().steady_state.max_error);
        evals.push(r.summary().fk_evaluations as f64);
        let start = Instant::now();
        let r = plan(&dls);
        td.push(start.elapsed().as_secs_f64() * 1e3);
        ed.push(r.summary().steady_state.max_error);
    }
    let (mb, md) = (median(tb), median(td));
    println!(
        "== paper case 2 (iiwa 7 circle, 151 samples), {runs} runs each, one thread: BAS seeds 0..{runs}; DLS is deterministic, {runs} runs of one task =="
    );
    println!(
        "BAS  median {mb:.3} ms/plan  steady-state max error median {:.2e} m (worst {:.2e})  FK evals median {:.0}",
        median(eb.clone()),
        eb.iter().copied().fold(0.0, f64::max),
        median(evals)
    );
    println!(
        "DLS  median {md:.3} ms/plan  steady-state max error median {:.2e} m",
        median(ed)
    );
    println!("BAS/DLS time ratio {:.1}", mb / md);
}

/// The built-in iiwa 7's home pose, the start of both sides of the URDF comparison (a URDF
/// has no home of its own).
fn iiwa_home() -> Vec<f64> {
    let lib = RobotLibrary::built_in().expect("built-in robots");
    lib.get("kuka-iiwa7-r800").expect("iiwa7").home().to_vec()
}

/// The paper's KUKA case with the arm given as URDF instead of by id.
fn urdf_task() -> Task {
    let path = format!(
        "{}/tests/data/kuka-iiwa7-r800.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let urdf = std::fs::read_to_string(path).expect("test URDF");
    task(|v| {
        v["robot"] = serde_json::json!({ "urdf": urdf });
        v["initial_joints"] = serde_json::json!(iiwa_home());
        v["solver"] = serde_json::json!({ "algorithm": "bas", "seed": 1, "error_band": 1e-5 });
    })
}

/// Nanoseconds per position evaluation of `task`'s chain over `n` calls.
fn fk_ns(task: &Task, n: usize) -> f64 {
    let chain = task.robot().chain();
    let mut q = [0.1, 0.5, -0.3, -1.2, 0.4, 0.9, 0.2];
    let start = Instant::now();
    for _ in 0..n {
        q[0] += 1e-9;
        black_box(chain.position(black_box(&q)));
    }
    start.elapsed().as_secs_f64() * 1e9 / n as f64
}

/// URDF (general serial chain) against standard DH for the same arm, alternating.
fn urdf_report() {
    let mut dh = task(|v| v["initial_joints"] = serde_json::json!(iiwa_home()));
    dh = dh.with_seed(1);
    let urdf = urdf_task();
    let (mut fd, mut fu, mut pd, mut pu) = (vec![], vec![], vec![], vec![]);
    for _ in 0..15 {
        fd.push(fk_ns(&dh, 2_000_000));
        fu.push(fk_ns(&urdf, 2_000_000));
        for (t, out) in [(&dh, &mut pd), (&urdf, &mut pu)] {
            let start = Instant::now();
            let r = plan(t);
            out.push(start.elapsed().as_secs_f64() * 1e3);
            assert_eq!(r.summary().velocity_violations, 0);
        }
    }
    let (fd, fu, pd, pu) = (median(fd), median(fu), median(pd), median(pu));
    println!("== iiwa 7 as URDF (serial chain) vs standard DH, 15 alternating rounds ==");
    println!(
        "FK position  DH {fd:.1} ns  URDF {fu:.1} ns  URDF/DH {:.2}",
        fu / fd
    );
    println!(
        "case 2 plan  DH {pd:.3} ms  URDF {pu:.3} ms  URDF/DH {:.2}",
        pu / pd
    );
}

/// Peak heap of planning `n` samples, above what was live before.
fn peak_bytes(samples: usize) -> usize {
    let t = task(|v| v["duration"] = serde_json::json!((samples - 1) as f64 * 0.2));
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let traj = plan(&t);
    let peak = PEAK.load(Ordering::Relaxed) - base;
    assert_eq!(traj.len(), samples);
    drop(traj);
    peak
}

fn memory_report() {
    println!("== peak heap while planning (BAS, iiwa 7) ==");
    for n in [25_000, 50_000, 100_000] {
        let b = peak_bytes(n);
        println!(
            "{n:>7} samples: peak {:.2} MB, {:.0} bytes/sample",
            b as f64 / 1e6,
            b as f64 / n as f64
        );
    }
}

/// Runs `f`, pushing its wall time (ms) onto `out`; returns `f`'s answer.
fn timed<T>(out: &mut Vec<f64>, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let r = f();
    out.push(start.elapsed().as_secs_f64() * 1e3);
    r
}

/// Nanoseconds per call of a position routine over `calls` calls.
fn fk_ns_of(calls: usize, position: impl Fn(&[f64]) -> nalgebra::Vector3<f64>) -> f64 {
    let mut q = [0.1, 0.5, -0.3, -1.2, 0.4, 0.9, 0.2];
    let start = Instant::now();
    for _ in 0..calls {
        q[0] += 1e-9;
        black_box(position(black_box(&q)));
    }
    start.elapsed().as_secs_f64() * 1e9 / calls as f64
}

/// basplan against the references on paper case 2, alternating over 31 rounds.
fn references_report() {
    let urdf_path = format!(
        "{}/tests/data/kuka-iiwa7-r800.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let urdf = std::fs::read_to_string(&urdf_path).expect("test URDF");
    let minimal = reference::MinimalChain::from_urdf(&urdf, "joint_ee");
    // Full Gauss–Newton steps: the stronger reference (k's default halves every step).
    let karm = reference::KArm::new(&urdf_path, "joint_ee", 1e-5, 1.0, 100);
    let karm_default = reference::KArm::new(&urdf_path, "joint_ee", 1e-5, 0.5, 100);
    let (bas, dls) = (bas_task(), dls_task());
    // BAS with its directions drawn in the task space (the default `directions`).
    let bas_task_space = task(
        |v| v["solver"] = serde_json::json!({ "algorithm": "bas", "seed": 1, "error_band": 1e-5, "directions": "task" }),
    );
    let n = bas.samples();
    let settle = (n - 1) / 5;
    let targets: Vec<_> = (0..n).map(|k| bas.target(k)).collect();
    let start = plan(&bas).joints(0).to_vec();
    let chain = bas.robot().chain();
    // The three chains are one arm: the URDF's flange is the built-in's DH flange.
    for q in [start.clone(), vec![0.1, 0.5, -0.3, -1.2, 0.4, 0.9, 0.2]] {
        let p = chain.position(&q);
        assert!((p - minimal.position(&q)).norm() < 1e-12, "minimal chain");
        assert!((p - karm.position(&q)).norm() < 1e-12, "k's chain");
    }
    let rounds = 31;
    let (mut tb, mut tk, mut td, mut tm) = (vec![], vec![], vec![], vec![]);
    let (mut td_cold, mut tm_cold) = (vec![], vec![]);
    let (mut tk_default, mut ek_default) = (vec![], 0.0);
    let (mut fb, mut fm, mut fk) = (vec![], vec![], vec![]);
    let (mut tt, mut et, mut flagged_t, mut evals_t) = (vec![], vec![], 0, vec![]);
    let (mut eb, mut flagged, mut ek, mut kfail, mut ed, mut em) = (vec![], 0, 0.0, 0, 0.0, 0.0);
    let tolerance = 1e-5 * 0.01;
    let fk_calls = 200_000;
    for round in 0..rounds {
        let r = plan(&bas.with_seed(round));
        tb.push(r.summary().solve_ms);
        eb.push(r.summary().steady_state.max_error);
        flagged += r.summary().flagged_samples;
        let r = plan(&bas_task_space.with_seed(round));
        tt.push(r.summary().solve_ms);
        et.push(r.summary().steady_state.max_error);
        evals_t.push(r.summary().fk_evaluations as f64);
        flagged_t += r.summary().flagged_samples;
        // Each DLS twice in a row, right after one of `k`'s circles (each after each on
        // alternate rounds): a tenth of a millisecond is short enough that what `k`
        // leaves behind shows in the first run (mostly glibc consolidating the small
        // blocks `k` freed, at the first allocation over about 1 kB: both DLS keep
        // their joints, so both pay it), so the first is the cold figure and the
        // second the warm one.
        let mut basplan_dls = || {
            for times in [&mut td_cold, &mut td] {
                let r = plan(&dls);
                times.push(r.summary().solve_ms);
                ed = r.summary().steady_state.max_error;
            }
        };
        let mut minimal_dls = || {
            let dls = || {
                reference::minimal_dls(&minimal, &targets, &start, (0.01, 20, tolerance), settle)
            };
            timed(&mut tm_cold, dls);
            let minimal_plan = timed(&mut tm, dls);
            assert_eq!(
                minimal_plan.joints.len(),
                n * start.len(),
                "minimal DLS joints"
            );
            em = minimal_plan.worst;
        };
        let mut k_full = || {
            let solved = timed(&mut tk, || karm.circle(&targets, &start, settle));
            (ek, kfail) = (solved.position, solved.failed);
        };
        let mut k_default = || {
            let solved = timed(&mut tk_default, || {
                karm_default.circle(&targets, &start, settle)
            });
            ek_default = solved.position;
        };
        if round % 2 == 0 {
            k_full();
            basplan_dls();
            k_default();
            minimal_dls();
        } else {
            k_default();
            basplan_dls();
            k_full();
            minimal_dls();
        }
        fb.push(fk_ns_of(fk_calls, |q: &[f64]| chain.position(q)));
        fm.push(fk_ns_of(fk_calls, |q: &[f64]| minimal.position(q)));
        fk.push(fk_ns_of(fk_calls / 10, |q: &[f64]| karm.position(q)));
    }
    let (tb, tk, td, tm) = (median(tb), median(tk), median(td), median(tm));
    let (fb, fm, fk) = (median(fb), median(fm), median(fk));
    println!(
        "== references on paper case 2 ({n} samples), {rounds} alternating rounds, medians =="
    );
    println!(
        "BAS 1e-5 band   {tb:.3} ms (solve; the executable motion apart)  steady max error median {:.2e} m (worst {:.2e}), {flagged} flagged over {rounds} seeds",
        median(eb.clone()),
        eb.iter().copied().fold(0.0, f64::max)
    );
    println!(
        "k JacobianIk    {tk:.3} ms (full steps)  steady max error {ek:.2e} m, {kfail} samples not converged"
    );
    let tk_default = median(tk_default);
    println!(
        "k, step 0.5     {tk_default:.3} ms  steady max error {ek_default:.2e} m (k's default multiplier)"
    );
    println!(
        "BAS / k         {:.2} (k's default multiplier: {:.2})",
        tb / tk,
        tb / tk_default
    );
    let tt = median(tt);
    println!(
        "BAS task dirs (the default)  {tt:.3} ms (solve)  steady max error median {:.2e} m (worst {:.2e}), {flagged_t} flagged over {rounds} seeds, FK evals median {:.0}",
        median(et.clone()),
        et.iter().copied().fold(0.0, f64::max),
        median(evals_t)
    );
    println!("BAS task / k    {:.2}", tt / tk);
    // The accuracy over more seeds than the timing rounds: flagged samples and the worst
    // steady-state error of both direction draws, seeds 0 to 50.
    let seeds = 51;
    for (name, t) in [("paper's", &bas), ("task", &bas_task_space)] {
        let (mut flagged, mut worst) = (0, 0.0f64);
        for seed in 0..seeds {
            let r = plan(&t.with_seed(seed));
            flagged += r.summary().flagged_samples;
            worst = worst.max(r.summary().steady_state.max_error);
        }
        println!(
            "BAS {name:7} dirs {flagged} flagged over {seeds} seeds, worst steady max error {worst:.2e} m"
        );
    }
    let (td_cold, tm_cold) = (median(td_cold), median(tm_cold));
    println!(
        "DLS             {td:.3} ms (solve; warm, cold {td_cold:.3} ms)  steady max error {ed:.2e} m"
    );
    println!(
        "minimal DLS     {tm:.3} ms (warm, cold {tm_cold:.3} ms)  steady max error {em:.2e} m"
    );
    println!(
        "DLS / minimal   {:.2} warm, {:.2} cold",
        td / tm,
        td_cold / tm_cold
    );
    println!(
        "FK position     basplan {fb:.1} ns  minimal chain {fm:.1} ns  k {fk:.1} ns  basplan / minimal {:.2}",
        fb / fm
    );
}

/// BAS and DLS holding the flange's orientation on paper case 2, against `k` with the
/// full pose constrained on the same circle, alternating over 31 rounds (issue 17).
fn pose_report() {
    let urdf_path = format!(
        "{}/tests/data/kuka-iiwa7-r800.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let hold = |solver: serde_json::Value| {
        task(|v| {
            v["path"]["orientation"] = serde_json::json!({"type": "hold"});
            v["solver"] = solver;
        })
    };
    let bas = hold(serde_json::json!({"algorithm": "bas", "seed": 1}));
    let dls = hold(serde_json::json!({"algorithm": "dls"}));
    let n = bas.samples();
    let settle = (n - 1) / 5;
    let targets: Vec<_> = (0..n).map(|k| bas.target(k)).collect();
    let start = plan(&bas).joints(0).to_vec();
    let bands = (bas.error_band(), bas.orientation_band());
    let karm = reference::KArm::holding(&urdf_path, "joint_ee", bands, 1.0, 100, &start);
    let rounds = 31;
    let (mut tb, mut td, mut tk) = (vec![], vec![], vec![]);
    let (mut eb, mut ob, mut flagged) = (vec![], vec![], 0);
    let (mut ed, mut od, mut solved) = (0.0, 0.0, reference::Solved::default());
    for round in 0..rounds {
        let r = plan(&bas.with_seed(round));
        tb.push(r.summary().solve_ms);
        eb.push(r.summary().steady_state.max_error);
        ob.push(
            r.summary()
                .orientation
                .as_ref()
                .map_or(f64::NAN, |o| o.steady_state_max_error),
        );
        flagged += r.summary().flagged_samples;
        let r = plan(&dls);
        td.push(r.summary().solve_ms);
        ed = r.summary().steady_state.max_error;
        od = r
            .summary()
            .orientation
            .as_ref()
            .map_or(f64::NAN, |o| o.steady_state_max_error);
        solved = timed(&mut tk, || karm.circle(&targets, &start, settle));
    }
    let (tb, td, tk) = (median(tb), median(td), median(tk));
    println!(
        "== orientation held on paper case 2 ({n} samples; bands {:.0e} m, {:.0e} rad), {rounds} alternating rounds, medians ==",
        bands.0, bands.1
    );
    println!(
        "BAS hold        {tb:.3} ms (solve)  steady max errors median {:.2e} m, {:.2e} rad; {flagged} flagged over {rounds} seeds",
        median(eb),
        median(ob)
    );
    println!("DLS hold        {td:.3} ms (solve)  steady max errors {ed:.2e} m, {od:.2e} rad");
    println!(
        "k full pose     {tk:.3} ms (full steps)  steady max errors {:.2e} m, {:.2e} rad, {} samples not converged",
        solved.position, solved.orientation, solved.failed
    );
    println!(
        "BAS / k {:.2}   DLS / k {:.2}   (TRAC-IK, from the issue, not measured here: 63-74 ms)",
        tb / tk,
        td / tk
    );
}

/// The paper's KUKA circle run for 400 s (13 laps of 30 s) under the constant law, with
/// each redundancy objective and without (issue 17): what each keeps of the band and of
/// the limits, how far the joints move from where they were a lap before (from the third
/// lap on), and what the objective costs in joint travel and time.
fn redundancy_report() {
    println!("== the KUKA circle for 400 s (13 laps of 30 s, 2001 samples), constant law ==");
    println!(
        "solver objective         flagged  max error   min margin  lap repeat  travel    solve"
    );
    for solver in ["bas", "dls"] {
        for objective in [
            None,
            Some("least_motion"),
            Some("joint_centering"),
            Some("limit_margin"),
        ] {
            let t = task(|v| {
                v["duration"] = serde_json::json!(400.0);
                v["path"]["period"] = serde_json::json!(30.0);
                v["solver"] = serde_json::json!({"algorithm": solver, "seed": 1});
                if let Some(o) = objective {
                    v["redundancy"] = serde_json::json!({"objective": o});
                }
            });
            let r = plan(&t);
            let s = r.summary();
            let lap = 150;
            let mut repeat: f64 = 0.0;
            for k in 2 * lap..r.len() {
                for (now, before) in r.joints(k).iter().zip(r.joints(k - lap)) {
                    repeat = repeat.max((now - before).abs().to_degrees());
                }
            }
            println!(
                "{solver:6} {:16} {:7}  {:.2e} m  {:9.3}   {:8.2}°  {:6.1} rad  {:6.1} ms",
                objective.unwrap_or("(none)"),
                s.flagged_samples,
                s.max_error,
                s.min_limit_margin.unwrap_or(f64::NAN),
                repeat,
                s.total_joint_travel,
                s.solve_ms
            );
        }
    }
}

fn benches(c: &mut Criterion) {
    redundancy_report();
    pose_report();
    references_report();
    side_by_side_report();
    memory_report();
    urdf_report();
    let lib = RobotLibrary::built_in().expect("built-in robots");
    let robot = lib.get("kuka-iiwa7-r800").expect("iiwa7");
    let chain = robot.chain();
    let mut q = [0.1, 0.5, -0.3, -1.2, 0.4, 0.9, 0.2];
    c.bench_function("fk_position_iiwa7", |b| {
        b.iter(|| {
            q[0] += 1e-9;
            black_box(chain.position(black_box(&q)))
        })
    });
    // Baseline for the position routine: the full flange pose by composing frames.
    c.bench_function("fk_pose_iiwa7", |b| {
        b.iter(|| {
            q[0] += 1e-9;
            black_box(chain.pose(black_box(&q)))
        })
    });
    let (bas, dls) = (bas_task(), dls_task());
    c.bench_function("plan_case2_bas_1e-5", |b| b.iter(|| black_box(plan(&bas))));
    c.bench_function("plan_case2_dls", |b| b.iter(|| black_box(plan(&dls))));
}

criterion_group!(planner, benches);
criterion_main!(planner);
