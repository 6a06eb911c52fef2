//! The core's layering, read from the source: each core module imports only modules below
//! it, so the core reads top-down (kinematics, robot, motion, solve, task, trajectory, plan,
//! setpoints, compare) and nothing imports upward. `validation` and `names` are the
//! floor every layer may use; `http` and the binary sit on top.

use std::path::Path;

/// The core modules, lowest first.
const LAYERS: [&str; 11] = [
    "names",
    "validation",
    "kinematics",
    "robot",
    "motion",
    "solve",
    "task",
    "trajectory",
    "plan",
    "setpoints",
    "compare",
];

/// What the crate root re-exports, by the module that defines it.
const ROOT_EXPORTS: [(&str, &str); 12] = [
    ("FieldError", "validation"),
    ("Limits", "validation"),
    ("ValidationError", "validation"),
    ("Robot", "robot"),
    ("RobotInfo", "robot"),
    ("RobotLibrary", "robot"),
    ("PlanRequest", "task"),
    ("Task", "task"),
    ("Trajectory", "trajectory"),
    ("Summary", "trajectory"),
    ("PlanError", "plan"),
    ("plan_with", "plan"),
];

/// The core module a source file belongs to (its first path component under `src/`).
fn module_of(relative: &Path) -> Option<&str> {
    let first = relative.components().next()?.as_os_str().to_str()?;
    Some(first.strip_suffix(".rs").unwrap_or(first))
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src readable").flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_core_module_imports_upward() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let mut upward = Vec::new();
    let mut checked = 0;
    for file in files {
        let relative = file.strip_prefix(&src).expect("under src");
        let Some(own) = module_of(relative).and_then(rank) else {
            continue;
        };
        checked += 1;
        let text = std::fs::read_to_string(&file).expect("source");
        // Test code may reach anything; only the module's own code is layered.
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (n, line) in code.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue;
            }
            for used in line.split("crate::").skip(1) {
                let name: String = used
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                let module = ROOT_EXPORTS
                    .iter()
                    .find(|(item, _)| *item == name)
                    .map_or(name.as_str(), |(_, m)| m);
                if let Some(r) = rank(module)
                    && r > own
                {
                    upward.push(format!("{}:{}: {}", relative.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(checked > 30, "only {checked} core files read");
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
}

#[test]
fn no_source_file_is_over_600_lines_or_silences_dead_code() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    for file in files {
        let text = std::fs::read_to_string(&file).expect("source");
        let lines = text.lines().count();
        assert!(lines <= 600, "{}: {lines} lines", file.display());
        assert!(
            !text.contains("allow(dead_code)"),
            "{} silences dead code",
            file.display()
        );
    }
}
