//! The markdown of docs/faults.md: every scripted fault a set of runs tried, how often it acted,
//! and what held (`tidebench check --faults-table`; CI re-derives the file and diffs it).

use crate::summary::Summary;

/// The markdown of docs/faults.md's tables for these runs: every fault tried (how often its
/// window was on and how often it acted) and every invariant (limit, value, held).
/// `table_path` names the file in the command line the text gives for itself.
pub fn markdown(runs: &[&Summary], table_path: &str) -> String {
    let names: Vec<&str> = runs.iter().map(|s| s.scenario_file.as_str()).collect();
    let mut out = format!(
        "# Faults tried and what held\n\n\
         Written by `tidebench check {} --faults-table {table_path}` (do not edit by hand; \
         the fault model and the scenario format are in scenarios/README.md and \
         bench-rig/src/faults). \"periods on\": control periods of the scenario with the fault's \
         window open (for a pump trip, also while the pump ramps back); \"periods acted\": periods in which it changed something (a frame \
         dropped, delayed, duplicated, reordered, replayed or frozen; a reading changed; steps \
         lost; the drive held at the stop; the pump below rated flow). Both come from the \
         recording's `fault_active` and `fault_effect` columns.\n\n",
        names.join(" ")
    );
    out.push_str(
        "| scenario | controller | fault | window (s) | periods on | periods acted | acted / on |\n|---|---|---|---|---:|---:|---:|\n",
    );
    for s in runs {
        for c in &s.controllers {
            let Some(f) = &c.run.faults else { continue };
            for x in &f.faults {
                let share = if x.active_periods > 0 {
                    format!("{:.3}", x.effect_periods as f64 / x.active_periods as f64)
                } else {
                    "-".into()
                };
                out.push_str(&format!(
                    "| {} | {} | {} | {}–{} | {} | {} | {share} |\n",
                    s.scenario,
                    c.run.name,
                    x.label,
                    x.start_s,
                    x.end_s,
                    x.active_periods,
                    x.effect_periods
                ));
            }
        }
    }
    out.push_str("\n| scenario | controller | what must hold | limit | value | held |\n|---|---|---|---:|---:|---|\n");
    for s in runs {
        for c in &s.controllers {
            if c.run.faults.is_none() {
                continue;
            }
            for v in &c.verdicts {
                out.push_str(&format!(
                    "| {} | {} | {} | {} | {} | {} |\n",
                    s.scenario,
                    c.run.name,
                    v.check,
                    v.limit,
                    if v.value.abs() >= 1e4 || v.value.fract() == 0.0 {
                        format!("{}", v.value)
                    } else {
                        format!("{:.4}", v.value)
                    },
                    if v.passed { "yes" } else { "**NO**" }
                ));
            }
        }
    }
    out
}
