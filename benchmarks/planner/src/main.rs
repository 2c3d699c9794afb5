//! `cargo run -p skillchain-planner-bench -- [TASKS_CSV] [OUT_DIR]`: plans every intent of
//! SkillChain-RTD's `tasks.csv` (default `$SKILLCHAIN_RTD_TASKS` or `../shared/skillchain-rtd/tasks.csv`),
//! `benchmarks/intents/tuning.csv` and `benchmarks/intents/unwritten.csv` with the catalog planner
//! and with the rule planner it replaced, and writes a markdown table of exact / wrong / no plan
//! per set and planner (`README.md`), a chart of the exact share (`exact.png`, `exact.svg`) and
//! every miss of the catalog planner (`misses.md`) into OUT_DIR (default
//! `benchmarks/results/planner`); `benchmarks/intents/styles.csv`, `held-out-2.csv` and
//! `held-out-3.csv`, held out, are counted but their misses are not written, so that nobody tunes to them. Decomposition `none` (and
//! `unsupported:VERB`) means no plan is right.
//! `-- score-live INTENTS_CSV REQUESTS_CSV` scores a live demo's `requests.csv` instead
//! (`live_score.rs`); `-- list-intents INTENTS_CSV` prints a set's intents, one per line.

mod live_score;
mod rule_baseline;

use skillchain_catalog_planner::plan_intent;
use skillchain_plan::{Catalog, Conditions, Plan};
use skillchain_report::{bar_chart, Axes, Group};
use skillchain_sim::FleetRoles;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

struct Row {
    task: String,
    /// `None`: the intent must get no plan.
    truth: Option<String>,
}

fn read_set(path: &Path) -> Result<Vec<Row>, String> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    reader
        .records()
        .enumerate()
        .map(|(i, r)| {
            let r = r.map_err(|e| format!("{}:{}: {e}", path.display(), i + 2))?;
            match (r.get(1), r.get(2)) {
                (Some(task), Some(truth)) => Ok(Row {
                    task: task.trim().to_string(),
                    // `unsupported:VERB`: an action no robot has; only a refusal is right.
                    truth: (truth != "none" && !truth.starts_with("unsupported:"))
                        .then(|| truth.to_string()),
                }),
                _ => Err(format!(
                    "{}:{}: expected ID,Task,Decomposition",
                    path.display(),
                    i + 2
                )),
            }
        })
        .collect()
}

#[derive(Default)]
struct Counts {
    exact: usize,
    wrong: usize,
    no_plan: usize,
    /// Plans the conditions forbid (counted among `wrong`): the round would FAIL on them.
    infeasible: usize,
    /// Rows whose only right answer is no plan (`none`, `unsupported:VERB`), and how many of
    /// them were refused (counted among `exact`).
    refusals_due: usize,
    refused: usize,
}

/// How a planner did on one set, and what it got wrong.
fn score(
    rows: &[Row],
    conditions: &Conditions,
    planner: impl Fn(&str) -> Result<Plan, String>,
) -> (Counts, Vec<String>) {
    let mut counts = Counts::default();
    let mut misses = Vec::new();
    for row in rows {
        let answer = planner(&row.task);
        if row.truth.is_none() {
            counts.refusals_due += 1;
            counts.refused += usize::from(answer.is_err());
        }
        let right = match (&answer, &row.truth) {
            (Ok(plan), Some(truth)) => plan.to_text() == *truth,
            (Err(_), None) => true,
            _ => false,
        };
        if right {
            counts.exact += 1;
            continue;
        }
        match &answer {
            Ok(plan) => {
                counts.wrong += 1;
                counts.infeasible += usize::from(conditions.check(plan).is_err());
            }
            Err(_) => counts.no_plan += 1,
        }
        let got = answer.map_or_else(|e| format!("no plan ({e})"), |p| abbreviate(&p.to_text()));
        let want = row.truth.as_deref().map_or("no plan".into(), abbreviate);
        misses.push(format!(
            "- {:?}\n  - want `{want}`\n  - got `{got}`",
            row.task
        ));
    }
    (counts, misses)
}

/// Plans with the fetch written `F` and the transfer `T`, as `benchmarks/intents/README.md` does.
fn abbreviate(plan: &str) -> String {
    plan.replace(
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
        "F",
    )
    .replace("Atlas:Grasp;Atlas:Navigate;Atlas:Deposit", "T")
}

fn percent(part: usize, whole: usize) -> String {
    format!("{:.0} %", 100.0 * part as f64 / whole.max(1) as f64)
}

fn run() -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut args = std::env::args_os().skip(1).peekable();
    if args.peek().is_some_and(|a| a == "score-live") {
        let usage = "usage: catalog-planner score-live INTENTS_CSV REQUESTS_CSV";
        let intents: PathBuf = args.nth(1).ok_or(usage)?.into();
        let requests: PathBuf = args.next().ok_or(usage)?.into();
        return live_score::run(&intents, &requests);
    }
    if args.peek().is_some_and(|a| a == "list-intents") {
        let file: PathBuf = args
            .nth(1)
            .ok_or("usage: catalog-planner list-intents INTENTS_CSV")?
            .into();
        for row in read_set(&file)? {
            println!("{}", row.task);
        }
        return Ok(());
    }
    let tasks: PathBuf = args
        .next()
        .map(Into::into)
        .or_else(|| std::env::var_os("SKILLCHAIN_RTD_TASKS").map(Into::into))
        .unwrap_or_else(|| root.join("../shared/skillchain-rtd/tasks.csv"));
    let out: PathBuf = args
        .next()
        .map_or_else(|| root.join("benchmarks/results/planner"), Into::into);
    // (name, file, whether its misses may be shown)
    let sets = [
        ("SkillChain-RTD tasks.csv", tasks, true),
        (
            "tuning.csv",
            root.join("benchmarks/intents/tuning.csv"),
            true,
        ),
        (
            "unwritten.csv",
            root.join("benchmarks/intents/unwritten.csv"),
            true,
        ),
        (
            "styles.csv (held out, measured)",
            root.join("benchmarks/intents/styles.csv"),
            false,
        ),
        (
            "held-out-2.csv (held out, measured)",
            root.join("benchmarks/intents/held-out-2.csv"),
            false,
        ),
        (
            "held-out-3.csv (held out)",
            root.join("benchmarks/intents/held-out-3.csv"),
            false,
        ),
    ];
    let scores = score_sets(&sets)?;
    print!("{}", scores.table);
    let names: Vec<&str> = sets.iter().map(|(name, ..)| *name).collect();
    write_results(&out, &names, scores)
}

/// What the intent sets score: the table of counts, the misses file and the chart's bars.
struct Scores {
    table: String,
    misses: String,
    /// Exact plans in percent, per planner, one value per set.
    exact: [Group; 2],
}

/// Plans every set `(name, file, whether its misses may be shown)` with both planners.
fn score_sets(sets: &[(&str, PathBuf, bool)]) -> Result<Scores, String> {
    let (catalog, conditions) = (Catalog::skillchain_rtd(), Conditions::skillchain_rtd());
    let roles = FleetRoles::skillchain_rtd();
    let mut table = String::from(
        "| set | intents | planner | exact | wrong (infeasible) | no plan | refused of those with no work to do |\n|---|---:|---|---:|---:|---:|---:|\n",
    );
    let mut misses = String::from("# The catalog planner's misses\n\n`F` is a fetch (`Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit`), `T` a transfer (`Atlas:Grasp;Atlas:Navigate;Atlas:Deposit`).\n");
    let mut exact = [
        Group::new("rule planner (before)", Vec::new()),
        Group::new("catalog planner", Vec::new()),
    ];
    for (name, path, show_misses) in sets {
        let rows = read_set(path)?;
        let rules = score(&rows, &conditions, |t| {
            rule_baseline::rule_plan(t, &catalog, &roles)
                .ok_or_else(|| "the rules give none".into())
        });
        let planned = score(&rows, &conditions, |t| {
            plan_intent(t, &catalog, &conditions).map_err(|e| e.to_string())
        });
        for (bars, (planner, (c, _))) in exact.iter_mut().zip([
            ("rule planner (before)", &rules),
            ("catalog planner", &planned),
        ]) {
            bars.values
                .push((100.0 * c.exact as f64 / rows.len().max(1) as f64).round());
            let _ = writeln!(
                table,
                "| {name} | {} | {planner} | {} ({}) | {} ({}) | {} | {} of {} |",
                rows.len(),
                c.exact,
                percent(c.exact, rows.len()),
                c.wrong,
                c.infeasible,
                c.no_plan,
                c.refused,
                c.refusals_due
            );
        }
        let _ = write!(
            misses,
            "\n## {name}: {} of {}\n\n",
            planned.1.len(),
            rows.len()
        );
        if !show_misses {
            let _ = writeln!(
                misses,
                "(held out: not shown, so that nobody tunes to them)"
            );
            continue;
        }
        for m in &planned.1 {
            let _ = writeln!(misses, "{m}");
        }
    }
    Ok(Scores {
        table,
        misses,
        exact,
    })
}

/// Writes the chart, `README.md` (around the table) and `misses.md` into `out`.
fn write_results(out: &Path, names: &[&str], scores: Scores) -> Result<(), String> {
    let Scores {
        table,
        misses,
        exact,
    } = scores;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    bar_chart(
        &out.join("exact"),
        &Axes::new("Plans exactly right", "intent set", "exact plans (%)").with_y_range(0.0, 110.0),
        names,
        &exact,
    )
    .map_err(|e| e.to_string())?;
    let readme = format!(
        "# The catalog planner, before and after\n\n`cargo run -p skillchain-planner-bench` (deterministic: the same table every run).\n\
Exact: the plan equals the ground truth (for a `none` row: no plan). Wrong: another plan; in brackets how many of\n\
those the catalog's conditions forbid (a round whose answers are all such FAILS). No plan: none where one was expected.\n\
`tuning.csv` was looked at while the planner was written; `unwritten.csv` was committed before the planner and only\n\
measured; `tasks.csv` was read for its conventions, not tuned to; `styles.csv` (issue #33: nouns for actions, passive\n\
voice, clause order, questions, leading context, typos, actions no robot has) was written by a hand that never saw the\n\
planner and measured once before and once after a fix (`FINDINGS.md`); `held-out-2.csv` (the same styles, 99 intents,\n\
14 asking for actions no robot has) by another such hand, committed before any change it could measure, and measured\n\
once before and once after a fix; `held-out-3.csv` (the same styles and hurried operators' notes, 116 intents, 16 asking\n\
for actions no robot has) by a third such hand, committed before any change it could measure; the misses of none of\n\
the three are shown. For `none` and `unsupported:VERB` rows only no plan is right.\n\n{table}\n![exact plans per set and planner](exact.png)\n\nEvery miss of the catalog planner: `misses.md`; the held-out numbers and what was fixed after them: `FINDINGS.md`.\n"
    );
    for (file, text) in [("README.md", readme), ("misses.md", misses)] {
        let path = out.join(file);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("catalog-planner: {e}");
            ExitCode::FAILURE
        }
    }
}
