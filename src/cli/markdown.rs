//! The comparison's tables as Markdown, as the command line prints them: Table 1 (equal
//! budgets), Table 2 (equal precision) and the BAS sweeps (Figs. 4–6), each cell from a
//! row of the report.

use basplan::compare::{Experiment, Report, Row, Stat};
use std::fmt::Write as _;

/// The tables of `report` as Markdown.
pub(crate) fn markdown(report: &Report) -> String {
    let mut out = String::new();
    let pm = |s: Stat| format!("{:.3e} ± {:.1e}", s.mean, s.std);
    let ms = |s: Stat| format!("{:.2} ± {:.2}", s.mean, s.std);
    let _ = writeln!(
        out,
        "Robot `{}`, {} samples, {} runs per row (seeds {}..={}).\n",
        report.robot,
        report.samples,
        report.options.runs,
        report.seeds.first().unwrap_or(&0),
        report.seeds.last().unwrap_or(&0)
    );
    for (experiment, title) in [
        (
            Experiment::BudgetEvaluations,
            "Equal budget: FK evaluations (Table 1)",
        ),
        (Experiment::BudgetTime, "Equal budget: wall time (Table 1)"),
    ] {
        let rows: Vec<&Row> = report.rows_of(experiment).collect();
        if rows.is_empty() {
            continue;
        }
        let _ = writeln!(
            out,
            "### {title}\n\n| algorithm | budget | steady-state mean \\|e\\| X (m) | Y (m) | Z (m) | max error (m), worst run | evaluations | time (ms) | violations |\n|---|---|---|---|---|---|---|---|---|"
        );
        for r in rows {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {:.3e} | {:.0} | {} | {} |",
                r.algorithm,
                r.setting,
                pm(r.steady_xyz[0]),
                pm(r.steady_xyz[1]),
                pm(r.steady_xyz[2]),
                r.worst_max_error,
                r.fk_evaluations.mean,
                ms(r.solve_ms),
                r.velocity_violations
            );
        }
        out.push('\n');
    }
    let rows: Vec<&Row> = report.rows_of(Experiment::Precision).collect();
    if !rows.is_empty() {
        let _ = writeln!(
            out,
            "### Equal precision: the whole path inside the band (Table 2)\n\n| algorithm | band | time (ms) | evaluations | failed runs | violations |\n|---|---|---|---|---|---|"
        );
        for r in rows {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {:.0} ± {:.0} | {} of {} | {} |",
                r.algorithm,
                r.setting.trim_start_matches("band="),
                ms(r.solve_ms),
                r.fk_evaluations.mean,
                r.fk_evaluations.std,
                r.failed_runs,
                r.runs,
                r.velocity_violations
            );
        }
        out.push('\n');
    }
    let rows: Vec<&Row> = report.rows_of(Experiment::Sweep).collect();
    if !rows.is_empty() {
        let _ = writeln!(
            out,
            "### BAS parameter sweeps (Figs. 4–6)\n\n| setting | time (ms) | steady-state max error (m) | RMS joint acceleration (rad/s²) | flagged runs | violations |\n|---|---|---|---|---|---|"
        );
        for r in rows {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} of {} | {} |",
                r.setting,
                ms(r.solve_ms),
                pm(r.steady_max_error),
                pm(r.rms_joint_acceleration),
                r.failed_runs,
                r.runs,
                r.velocity_violations
            );
        }
    }
    out
}
