//! The feasibility check's effect on the sweeps: accuracy of every method with the check off
//! (the paper's oracle), on (an infeasible answer votes but cannot win: the system's rule) and
//! emptied (an infeasible answer scored as an empty plan), the committed plans the check refuses,
//! and what the remaining wrong commits got wrong.

use crate::report::{bound, csv, fleet_name, markdown, strings, Group, Series};
use crate::sweep::Attack;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The area's goal: the committed plan right in this share of rounds (%) wherever f < N/3 and
/// the benign error is at most [`GOAL_ERROR`].
pub const GOAL_PERCENT: f64 = 99.5;
pub const GOAL_ERROR: f64 = 0.1;

fn percent(x: f64) -> String {
    format!("{x:.1}")
}

/// One table row per group: the fleet, each method off → on, then what the check refused.
fn rows(groups: &[&Group], methods: &[&str]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header = vec!["fleet".to_string(), "benign error".to_string()];
    header.extend(methods.iter().map(|m| format!("{m} off → on")));
    header.extend([
        format!("{} emptied", methods[0]),
        format!("{} infeasible commits off", methods[0]),
        "nothing feasible".to_string(),
        "some provider right".to_string(),
    ]);
    let rows = groups
        .iter()
        .map(|g| {
            let mut row = vec![fleet_name(&g.fleet), format!("{:.1}", g.fleet.error_rate)];
            row.extend((0..methods.len()).map(|m| {
                format!(
                    "{} → {}",
                    percent(g.percent(Series::Selected(m))),
                    percent(g.percent(Series::Checked(m)))
                )
            }));
            row.extend([
                percent(g.percent(Series::Emptied(0))),
                percent(g.percent(Series::Infeasible(0))),
                percent(g.percent(Series::NothingFeasible)),
                percent(g.percent(Series::SomeRight)),
            ]);
            row
        })
        .collect();
    (header, rows)
}

fn table(groups: &[&Group], methods: &[&str]) -> String {
    let (header, rows) = rows(groups, methods);
    markdown(&header, &rows)
}

/// The feedback sweep ([`crate::sweep::feedback_grid`]): per generic-mistakes fleet, how the
/// checked oracle's accuracy, its rounds with nothing feasible and the questions it puts to each
/// provider change as it asks again, told why, 0, 1 and 2 times.
pub fn feedback_markdown(groups: &[Group], methods: &[&str]) -> String {
    format!(
        "# Feedback sweep\n\n{}\n\n{}",
        feedback_intro(),
        feedback_table(groups, methods)
    )
}

/// The FINDINGS.md section of the feedback sweep: what it is, and its table.
pub fn feedback_findings(groups: &[Group], methods: &[&str]) -> String {
    format!(
        "### Feedback rounds on those mistakes\n\n{} Each row is 100 seeds × the 30 tasks; the \
         default of the daemon is `feedback_rounds = 1`.\n\n{}",
        feedback_intro(),
        feedback_table(groups, methods)
    )
}

fn feedback_intro() -> String {
    format!(
        "The generic-mistakes fleets (a random step of the catalog inserted, put in place of a \
         step, or a step moved), with the checked oracle asking a provider whose answer is not a \
         valid, feasible plan again, with the checker's reason, up to the daemon's \
         `feedback_rounds` times. A benign provider told why fixes its answer at the stand-ins' \
         rate ({:.0} %, `sim`'s `DEFAULT_FIX_RATE`) and otherwise answers afresh; an adversary \
         erring on its own errs again.",
        100.0 * skillchain_sim::DEFAULT_FIX_RATE
    )
}

fn feedback_table(groups: &[Group], methods: &[&str]) -> String {
    let rounds: Vec<usize> = {
        let mut r: Vec<usize> = groups.iter().map(|g| g.fleet.feedback_rounds).collect();
        r.sort_unstable();
        r.dedup();
        r
    };
    let arrow = |values: Vec<String>| values.join(" → ");
    let by_rounds = rounds
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let header = vec![
        "fleet".to_string(),
        "benign error".to_string(),
        format!(
            "{} checked right (%), feedback rounds {by_rounds}",
            methods[0]
        ),
        format!("nothing feasible (%), {by_rounds}"),
        format!("questions per provider and request, {by_rounds}"),
    ];
    let mut fleets: Vec<&Group> = groups
        .iter()
        .filter(|g| g.fleet.feedback_rounds == 0)
        .collect();
    fleets.sort_by(|a, b| {
        (a.fleet.adversaries, a.fleet.error_rate)
            .partial_cmp(&(b.fleet.adversaries, b.fleet.error_rate))
            .expect("error rates are numbers")
    });
    let rows: Vec<Vec<String>> = fleets
        .iter()
        .map(|base| {
            let same: Vec<&Group> = rounds
                .iter()
                .filter_map(|&n| {
                    groups.iter().find(|g| {
                        g.fleet.feedback_rounds == n
                            && crate::sweep::Fleet {
                                feedback_rounds: 0,
                                ..g.fleet
                            } == base.fleet
                    })
                })
                .collect();
            let asks = |g: &Group| {
                let (asks, questions) = g.runs.iter().fold((0, 0), |(a, q), r| {
                    (a + r.asks, q + r.tasks * g.fleet.providers)
                });
                format!("{:.2}", asks as f64 / questions as f64)
            };
            vec![
                fleet_name(&base.fleet),
                format!("{:.1}", base.fleet.error_rate),
                arrow(
                    same.iter()
                        .map(|g| percent(g.percent(Series::Checked(0))))
                        .collect(),
                ),
                arrow(
                    same.iter()
                        .map(|g| percent(g.percent(Series::NothingFeasible)))
                        .collect(),
                ),
                arrow(same.iter().map(|g| asks(g)).collect()),
            ]
        })
        .collect();
    markdown(&header, &rows)
}

/// The configurations of the area's goal: f < N/3 at benign error ≤ [`GOAL_ERROR`].
fn goal_groups<'a>(collusion: &'a [Group], noise: &'a [Group]) -> Vec<&'a Group> {
    let in_goal = |g: &&Group| {
        g.fleet.adversaries <= bound(g.fleet.providers) && g.fleet.error_rate <= GOAL_ERROR
    };
    // The noise sweep adds the error-free fleets; its 0.1 fleets are collusion's N = 4 ones, and
    // collusion's f = 0 fleet is the same under both attacks.
    collusion
        .iter()
        .filter(in_goal)
        .filter(|g| g.fleet.adversaries > 0 || g.fleet.attack == Attack::Same)
        .chain(noise.iter().filter(|g| g.fleet.error_rate == 0.0))
        .collect()
}

/// Wrong commits of method `m` by class, pooled over `groups`: per class, the count unchecked,
/// checked and emptied; the most frequent first.
fn classes(groups: &[&Group], m: usize) -> Vec<(String, [usize; 3])> {
    let mut pooled: BTreeMap<String, [usize; 3]> = BTreeMap::new();
    for r in groups.iter().flat_map(|g| &g.runs) {
        for (mode, wrong) in r.wrong[m].iter().enumerate() {
            for (class, n) in wrong {
                pooled.entry(class.clone()).or_default()[mode] += n;
            }
        }
    }
    let mut out: Vec<(String, [usize; 3])> = pooled.into_iter().collect();
    out.sort_by(|a, b| {
        let total = |c: &[usize; 3]| c.iter().sum::<usize>();
        total(&b.1).cmp(&total(&a.1)).then_with(|| a.0.cmp(&b.0))
    });
    out
}

fn classes_table(groups: &[&Group], methods: &[&str]) -> String {
    let header = vec![
        "what the committed wrong plan got wrong".to_string(),
        format!("{} off", methods[0]),
        format!("{} on", methods[0]),
        format!("{} emptied", methods[0]),
    ];
    let rows: Vec<Vec<String>> = classes(groups, 0)
        .into_iter()
        .map(|(c, counts)| {
            let mut row = vec![c];
            row.extend(counts.map(|n| n.to_string()));
            row
        })
        .collect();
    markdown(&header, &rows)
}

fn rounds(groups: &[&Group]) -> usize {
    groups.iter().flat_map(|g| &g.runs).map(|r| r.tasks).sum()
}

/// Wrong commits per class, for every group and method: the raw material of the class tables.
pub fn classes_csv(sweeps: &[(&str, &[Group])], methods: &[&str]) -> String {
    let header = strings(&[
        "sweep",
        "providers",
        "adversaries",
        "attack",
        "error_rate",
        "mistakes",
        "method",
        "class",
        "unchecked",
        "checked",
        "emptied",
    ]);
    let mut out = Vec::new();
    for (sweep, groups) in sweeps {
        for g in groups.iter() {
            for (m, method) in methods.iter().enumerate() {
                for (class, [a, b, c]) in classes(&[g], m) {
                    out.push(vec![
                        sweep.to_string(),
                        g.fleet.providers.to_string(),
                        g.fleet.adversaries.to_string(),
                        g.fleet.attack.to_string(),
                        g.fleet.error_rate.to_string(),
                        format!("{:?}", g.fleet.mistakes).to_lowercase(),
                        method.to_string(),
                        class,
                        a.to_string(),
                        b.to_string(),
                        c.to_string(),
                    ]);
                }
            }
        }
    }
    csv(&header, &out)
}

/// The sweeps the feasibility check is measured on, each run with the check off and on.
#[derive(Debug, Clone, Copy)]
pub struct CheckedSweeps<'a> {
    pub collusion: &'a [Group],
    pub noise: &'a [Group],
    pub generic: &'a [Group],
}

/// `feasibility.md`: every configuration off → on.
pub fn feasibility_markdown(sweeps: CheckedSweeps<'_>, methods: &[&str]) -> String {
    let mut out = String::from("# The feasibility check in the sweeps\n\n");
    out += "Each method off → on: committed plan = ground truth (% of rounds) without and with \
            the check (an infeasible answer votes but cannot win), on the same answers (same \
            seeds), each with its own reputations; \"emptied\": with infeasible answers scored \
            as empty plans instead. \"infeasible commits off\": rounds whose committed plan \
            without the check breaks the catalog's conditions; \"nothing feasible\": rounds no \
            answer passes, which the checked oracle plans nothing in.\n\n";
    for attack in [Attack::Same, Attack::EachItsOwn] {
        let gs: Vec<&Group> = sweeps
            .collusion
            .iter()
            .filter(|g| g.fleet.attack == attack)
            .collect();
        let _ = writeln!(out, "## Collusion, {attack}\n\n{}", table(&gs, methods));
    }
    let gs: Vec<&Group> = sweeps.noise.iter().collect();
    let _ = writeln!(out, "## Noise\n\n{}", table(&gs, methods));
    let gs: Vec<&Group> = sweeps.generic.iter().collect();
    let _ = writeln!(
        out,
        "## Generic mistakes (inserted, replaced or moved steps)\n\n{}",
        table(&gs, methods)
    );
    out
}

/// The FINDINGS.md section: the goal's configurations before and after, the failure classes,
/// colluders, the other error model.
pub fn findings_section(sweeps: CheckedSweeps<'_>, methods: &[&str]) -> String {
    let mut out = String::from("## The feasibility check (#17)\n\n");
    out +=
        "The catalog's conditions (`crates/plan/catalog/skillchain-rtd.json`, `conditions`: Atlas \
            moves; Grasp needs free hands and the object where Atlas is; Deposit needs the \
            object held; every Vulcan and Iris skill needs the object lying at its station; \
            nothing held at the end) are checked on every answer; an infeasible answer keeps its \
            place in the similarity matrix (it votes, and earns reputation, like any plan) but \
            can never win, in the evaluator, the daemon and the chaincode. \"off → on\": the \
            committed plan right (% of rounds) without and with the check, on the same answers; \
            \"emptied\": the rule first proposed, an infeasible answer scored as an empty plan. \
            Full tables: `feasibility.md`; per-class counts: `feasibility_classes.csv`.\n\n";
    goal_findings(&mut out, sweeps.collusion, sweeps.noise, methods);
    one_adversary_findings(&mut out, sweeps.collusion, methods);
    colluder_findings(&mut out, sweeps.collusion, methods);
    out += "\n- What limits the rest: every wrong plan the check lets through is feasible. A \
            doubled transfer cycle is the plan of a two-object task (tasks 4, 12, 20, 28, 29); a \
            missing final delivery leaves the object at a station, where four ground truths end \
            (17, 21 at Vulcan, 13, 25 at Iris); a dropped cycle or swapped steps that still move \
            the object where each robot needs it break no condition either. `Robot:Skill` plans \
            name no object and no place, so how many objects the intent is about and where it \
            wants them is in the intent, not the plan: no condition on the state can tell these \
            from the right plan. Selection is also capped by \"some provider right\". The \
            error model here is the project's own (observed mistakes, one per wrong answer); the \
            generic mistakes below are the check's test on errors it was not written around.\n";
    other_error_models(&mut out, sweeps.noise, sweeps.generic, methods);
    out
}

/// Where the findings read a method's series: the first method, LCS.
const LCS: usize = 0;

/// The goal's configurations (every f < N/3 at benign error ≤ the goal's): how many meet it and
/// the worst, without the check, with it and emptied, and what the wrong commits got wrong.
fn goal_findings(out: &mut String, collusion: &[Group], noise: &[Group], methods: &[&str]) {
    let goal = goal_groups(collusion, noise);
    let _ = writeln!(
        out,
        "### Every f < N/3 configuration at benign error ≤ {GOAL_ERROR} (goal ≥ {GOAL_PERCENT} %)\n\n{}",
        table(&goal, methods)
    );
    let met = |series: fn(usize) -> Series| {
        goal.iter()
            .filter(|g| g.percent(series(LCS)) >= GOAL_PERCENT)
            .count()
    };
    let worst =
        |series: fn(usize) -> Series| {
            goal.iter().map(|g| (g.percent(series(LCS)), *g)).fold(
                (f64::INFINITY, goal[0]),
                |a, b| if b.0 < a.0 { b } else { a },
            )
        };
    for (label, series) in [
        ("without the check", Series::Selected as fn(usize) -> Series),
        ("with it", Series::Checked),
        ("emptied", Series::Emptied),
    ] {
        let (low, g) = worst(series);
        let _ = writeln!(
            out,
            "- {} {label}: the goal is met in {} of {} configurations; the lowest accuracy is {} % \
             ({}, error {:.1}).",
            methods[LCS],
            met(series),
            goal.len(),
            percent(low),
            fleet_name(&g.fleet),
            g.fleet.error_rate,
        );
    }
    let _ = writeln!(
        out,
        "\nWhat the wrong commits of {} got wrong, pooled over these {} configurations ({} \
         rounds); \"(infeasible)\" marks the unchecked commits the check refuses:\n\n{}",
        methods[LCS],
        goal.len(),
        rounds(&goal),
        classes_table(&goal, methods)
    );
}

/// The configuration of the issue: N = 4, one adversary erring on its own.
fn one_adversary_findings(out: &mut String, collusion: &[Group], methods: &[&str]) {
    let issue: Vec<&Group> = collusion
        .iter()
        .filter(|g| {
            g.fleet.providers == 4
                && g.fleet.adversaries == 1
                && g.fleet.attack == Attack::EachItsOwn
        })
        .collect();
    if let Some(g) = issue.first() {
        let _ = writeln!(
            out,
            "\nN = 4, one adversary erring on its own, benign error 0.1 ({} rounds): {} {} % → \
             {} % (emptied {} %), ceiling (some provider right) {} %.\n\n{}",
            rounds(&issue),
            methods[LCS],
            percent(g.percent(Series::Selected(LCS))),
            percent(g.percent(Series::Checked(LCS))),
            percent(g.percent(Series::Emptied(LCS))),
            percent(g.percent(Series::SomeRight)),
            classes_table(&issue, methods)
        );
    }
}

/// Colluders (the same attack, every f): the largest loss against the unchecked oracle.
fn colluder_findings(out: &mut String, collusion: &[Group], methods: &[&str]) {
    let same: Vec<&Group> = collusion
        .iter()
        .filter(|g| g.fleet.attack == Attack::Same && g.fleet.adversaries > 0)
        .collect();
    let largest_loss = |series: fn(usize) -> Series| {
        same.iter()
            .map(|g| {
                (
                    g.percent(series(LCS)) - g.percent(Series::Selected(LCS)),
                    *g,
                )
            })
            .fold(
                (f64::INFINITY, same[0]),
                |a, b| if b.0 < a.0 { b } else { a },
            )
    };
    let (on, g_on) = largest_loss(Series::Checked);
    let (emptied, g_emptied) = largest_loss(Series::Emptied);
    let _ = writeln!(
        out,
        "\n- Colluders (same attack, every f from 1 to N − 1): the largest loss of {} against the \
         unchecked oracle is {:+.1} points with the check ({}) and {:+.1} emptied ({}). Final \
         Photography answers are feasible (the photograph is taken where Atlas deposited the \
         object), so the check cannot refuse them; with the check an infeasible answer keeps its \
         vote, so a round's scores and reputations are those of the unchecked oracle and only an \
         infeasible winner is replaced (property-tested in `crates/plan/tests/feasibility.rs`), whereas \
         an emptied answer loses its vote and its author's reputation.",
        methods[LCS],
        on,
        fleet_name(&g_on.fleet),
        emptied,
        fleet_name(&g_emptied.fleet),
    );
}

/// The noise sweep and the generic-mistakes sweep, with the latter's failure classes.
fn other_error_models(out: &mut String, noise: &[Group], generic: &[Group], methods: &[&str]) {
    let _ = writeln!(
        out,
        "\n### Noise\n\n{}",
        table(&noise.iter().collect::<Vec<_>>(), methods)
    );
    let _ = writeln!(
        out,
        "### Mistakes the conditions were not written around\n\nThe benign error model above is \
         the project's own (`skillchain_sim::Mistake`, chosen from what LLMs got wrong on \
         SkillChain-RTD). Here the benign providers, and the adversary erring on its own, make \
         generic mistakes instead: a random step of the catalog inserted, or put in place of a \
         step, or a step moved elsewhere (`mistakes=generic`).\n\n{}",
        table(&generic.iter().collect::<Vec<_>>(), methods)
    );
    let gen_all: Vec<&Group> = generic.iter().collect();
    let _ = writeln!(
        out,
        "What the wrong commits of {} got wrong, pooled over the generic-mistakes sweep ({} \
         rounds):\n\n{}",
        methods[LCS],
        rounds(&gen_all),
        classes_table(&gen_all, methods)
    );
}
