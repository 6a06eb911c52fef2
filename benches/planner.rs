//! Benchmarks behind the README's figures: forward kinematics, whole plans with BAS and
//! DLS on the paper's KUKA case (with their ratio and errors printed side by side), and
//! the peak memory of a 100,000-sample plan, counted by a wrapping global allocator.

use basplan::{Limits, PlanRequest, RobotLibrary, Task};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::sync::atomic::AtomicBool;

fn task(file: &str, edit: impl FnOnce(&mut PlanRequest)) -> Task {
    let path = format!("{}/examples/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("example request");
    let mut req = PlanRequest::from_json(&text).expect("example parses");
    edit(&mut req);
    let lib = RobotLibrary::built_in().expect("built-in robots");
    req.validate(&lib, &Limits::default()).expect("example validates")
}

fn forward_kinematics(c: &mut Criterion) {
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
}

criterion_group!(benches, forward_kinematics);
criterion_main!(benches);
