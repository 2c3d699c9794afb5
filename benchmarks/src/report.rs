//! The sweeps' results as CSV and Markdown tables and as written findings with their numbers.
//!
//! A [`Group`] holds the runs of one fleet, one per seed; accuracies are per-seed fractions of the
//! tasks, averaged over the seeds (every run has the same number of tasks).

use crate::sweep::{Attack, Fleet, RunResult};
use std::fmt::Write;

/// The runs of one fleet, one per seed, in seed order.
#[derive(Debug, Clone)]
pub struct Group {
    pub fleet: Fleet,
    pub seeds: Vec<u64>,
    pub runs: Vec<RunResult>,
}

/// One number a run reports, as a share of its tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Series {
    /// The plan selected by method `i` is the ground truth.
    Selected(usize),
    /// The plan selected by method `i` is an adversary's, and wrong.
    Captured(usize),
    /// The synthesised plan is the ground truth.
    Synthesized,
    /// The synthesised plan is right, no provider's plan was.
    Rebuilt,
    /// The synthesised plan is wrong, its pivot was right.
    Spoiled,
    /// Some provider answered the ground truth.
    SomeRight,
    /// With the feasibility check, the plan selected by method `i` is the ground truth.
    Checked(usize),
    /// With the check, the plan selected by method `i` is an adversary's, and wrong.
    CheckedCaptured(usize),
    /// Without the check, the plan selected by method `i` is infeasible.
    Infeasible(usize),
    /// Infeasible answers scored as empty plans: the plan selected by method `i` is right.
    Emptied(usize),
    /// No answer is a feasible plan: the checked oracle plans nothing.
    NothingFeasible,
}

impl Series {
    fn count(self, r: &RunResult) -> usize {
        match self {
            Series::Selected(m) => r.selected[m],
            Series::Captured(m) => r.captured[m],
            Series::Synthesized => r.synthesized,
            Series::Rebuilt => r.rebuilt,
            Series::Spoiled => r.spoiled,
            Series::SomeRight => r.some_right,
            Series::Checked(m) => r.checked[m],
            Series::CheckedCaptured(m) => r.checked_captured[m],
            Series::Infeasible(m) => r.infeasible[m],
            Series::Emptied(m) => r.emptied[m],
            Series::NothingFeasible => r.nothing_feasible,
        }
    }

    /// Column label, with the methods' names.
    pub fn label(self, methods: &[&str]) -> String {
        match self {
            Series::Selected(m) => methods[m].to_string(),
            Series::Captured(m) => format!("{} captured", methods[m]),
            Series::Synthesized => "synthesis".into(),
            Series::Rebuilt => "synthesis rebuilt".into(),
            Series::Spoiled => "synthesis spoiled".into(),
            Series::SomeRight => "some provider right".into(),
            Series::Checked(m) => format!("{} checked", methods[m]),
            Series::CheckedCaptured(m) => format!("{} checked captured", methods[m]),
            Series::Infeasible(m) => format!("{} infeasible", methods[m]),
            Series::Emptied(m) => format!("{} emptied", methods[m]),
            Series::NothingFeasible => "nothing feasible".into(),
        }
    }
}

impl Group {
    /// Per seed, the share of tasks counted by `series`, in [0, 1].
    pub fn shares(&self, series: Series) -> Vec<f64> {
        self.runs
            .iter()
            .map(|r| series.count(r) as f64 / r.tasks as f64)
            .collect()
    }

    /// The mean share over the seeds, in percent.
    pub fn percent(&self, series: Series) -> f64 {
        let s = self.shares(series);
        100.0 * s.iter().sum::<f64>() / s.len() as f64
    }
}

/// Groups runs by fleet, keeping the order of `fleets`; `runs[i]` belongs to `keys[i]`.
pub fn group(fleets: &[Fleet], keys: &[(usize, u64)], runs: Vec<RunResult>) -> Vec<Group> {
    let mut groups: Vec<Group> = fleets
        .iter()
        .map(|&fleet| Group {
            fleet,
            seeds: Vec::new(),
            runs: Vec::new(),
        })
        .collect();
    let mut keyed: Vec<((usize, u64), RunResult)> = keys.iter().copied().zip(runs).collect();
    keyed.sort_by_key(|(k, _)| *k);
    for ((fleet, seed), run) in keyed {
        groups[fleet].seeds.push(seed);
        groups[fleet].runs.push(run);
    }
    groups
}

fn percent(x: f64) -> String {
    format!("{x:.1}")
}

/// A Markdown table.
pub fn markdown(header: &[String], rows: &[Vec<String>]) -> String {
    let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
    let mut out = line(header);
    out += &line(&vec!["---".to_string(); header.len()]);
    for row in rows {
        out += &line(row);
    }
    out
}

/// A CSV document (the evaluator's writer, comma-separated).
pub fn csv(header: &[String], rows: &[Vec<String>]) -> String {
    skillchain_eval::data::csv_text(header, rows, b',')
}

/// The header of [`fleet_cells`].
const FLEET_HEADER: [&str; 5] = [
    "providers",
    "adversaries",
    "attack",
    "error_rate",
    "feedback_rounds",
];

/// A fleet's cells of a CSV row, under [`FLEET_HEADER`].
fn fleet_cells(f: &Fleet) -> Vec<String> {
    vec![
        f.providers.to_string(),
        f.adversaries.to_string(),
        if f.adversaries == 0 {
            "none".into()
        } else {
            f.attack.to_string()
        },
        f.error_rate.to_string(),
        f.feedback_rounds.to_string(),
    ]
}

/// Cells (a header's, a row's) from their texts.
pub(crate) fn strings(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

/// Every run of a sweep, one row per fleet and seed, with raw counts.
pub fn runs_csv(groups: &[Group], methods: &[&str]) -> String {
    let mut header = strings(&FLEET_HEADER);
    header.extend(strings(&["seed", "tasks"]));
    header.extend(methods.iter().map(|m| format!("{m}_right")));
    header.extend(methods.iter().map(|m| format!("{m}_captured")));
    header.extend(strings(&[
        "synthesis_right",
        "synthesis_rebuilt",
        "synthesis_spoiled",
        "some_provider_right",
    ]));
    header.extend(methods.iter().map(|m| format!("{m}_checked_right")));
    header.extend(methods.iter().map(|m| format!("{m}_checked_captured")));
    header.extend(methods.iter().map(|m| format!("{m}_infeasible")));
    header.extend(methods.iter().map(|m| format!("{m}_emptied_right")));
    header.extend(strings(&["nothing_feasible", "asks"]));
    let mut rows = Vec::new();
    for g in groups {
        for (seed, r) in g.seeds.iter().zip(&g.runs) {
            let mut row = fleet_cells(&g.fleet);
            row.push(seed.to_string());
            row.push(r.tasks.to_string());
            row.extend(r.selected.iter().map(usize::to_string));
            row.extend(r.captured.iter().map(usize::to_string));
            row.extend([r.synthesized, r.rebuilt, r.spoiled, r.some_right].map(|c| c.to_string()));
            for counts in [&r.checked, &r.checked_captured, &r.infeasible, &r.emptied] {
                row.extend(counts.iter().map(usize::to_string));
            }
            row.extend([r.nothing_feasible, r.asks].map(|c| c.to_string()));
            rows.push(row);
        }
    }
    csv(&header, &rows)
}

/// One row per fleet and series: mean, min and max over the seeds, in percent of the tasks.
pub fn summary_csv(groups: &[Group], series: &[Series], methods: &[&str]) -> String {
    let mut header = strings(&FLEET_HEADER);
    header.extend(strings(&[
        "series", "seeds", "mean_pct", "min_pct", "max_pct",
    ]));
    let mut rows = Vec::new();
    for g in groups {
        for &s in series {
            let shares = g.shares(s);
            let min = shares.iter().copied().fold(f64::INFINITY, f64::min);
            let max = shares.iter().copied().fold(0.0, f64::max);
            let mut row = fleet_cells(&g.fleet);
            row.extend([
                s.label(methods),
                shares.len().to_string(),
                format!("{:.2}", g.percent(s)),
                format!("{:.2}", 100.0 * min),
                format!("{:.2}", 100.0 * max),
            ]);
            rows.push(row);
        }
    }
    csv(&header, &rows)
}

/// The largest number of adversaries the f < N/3 bound tolerates.
pub fn bound(providers: usize) -> usize {
    providers.div_ceil(3) - 1
}

fn yes_no(yes: bool) -> String {
    if yes { "yes" } else { "**no**" }.into()
}

/// A row a group: its `leading` cells, then each of `series` in percent of the rounds.
fn percent_rows<'a>(
    groups: impl IntoIterator<Item = &'a Group>,
    series: &[Series],
    leading: impl Fn(&Group) -> Vec<String>,
) -> Vec<Vec<String>> {
    groups
        .into_iter()
        .map(|g| {
            let mut row = leading(g);
            row.extend(series.iter().map(|&s| percent(g.percent(s))));
            row
        })
        .collect()
}

fn selected(methods: &[&str]) -> Vec<Series> {
    (0..methods.len()).map(Series::Selected).collect()
}

/// The collusion tables: accuracy per method, then how often an adversary's wrong plan was
/// committed, one pair of tables per attack.
pub fn collusion_markdown(groups: &[Group], methods: &[&str]) -> String {
    let mut out = String::new();
    for attack in [Attack::Same, Attack::EachItsOwn] {
        let rows_of = |series: &[Series]| {
            let of_attack = groups.iter().filter(|g| g.fleet.attack == attack);
            percent_rows(of_attack, series, |g| {
                let f = &g.fleet;
                vec![
                    f.providers.to_string(),
                    f.adversaries.to_string(),
                    yes_no(f.adversaries <= bound(f.providers)),
                    yes_no(2 * f.adversaries < f.providers),
                ]
            })
        };
        let mut header = strings(&["N", "f", "f < N/3", "f < N/2"]);
        let mut series = selected(methods);
        series.push(Series::SomeRight);
        header.extend(series.iter().map(|s| s.label(methods)));
        let _ = writeln!(
            out,
            "### {attack}: committed plan = ground truth (% of rounds)\n"
        );
        out += &markdown(&header, &rows_of(&series));
        let captured: Vec<Series> = (0..methods.len()).map(Series::Captured).collect();
        let mut header = strings(&["N", "f", "f < N/3", "f < N/2"]);
        header.extend(methods.iter().map(|m| m.to_string()));
        let _ = writeln!(
            out,
            "\n### {attack}: committed plan is an adversary's wrong plan (% of rounds)\n"
        );
        out += &markdown(&header, &rows_of(&captured));
        out += "\n";
    }
    out
}

/// The noise table: accuracy per method and error rate, for each fleet.
pub fn noise_markdown(groups: &[Group], methods: &[&str]) -> String {
    let mut series = selected(methods);
    series.push(Series::SomeRight);
    let mut header = strings(&["fleet", "benign error rate"]);
    header.extend(series.iter().map(|s| s.label(methods)));
    let rows = percent_rows(groups, &series, |g| {
        vec![fleet_name(&g.fleet), format!("{:.1}", g.fleet.error_rate)]
    });
    format!(
        "### committed plan = ground truth (% of rounds)\n\n{}",
        markdown(&header, &rows)
    )
}

/// The synthesis table: each selection method against the synthesised plan.
pub fn synthesis_markdown(groups: &[Group], methods: &[&str]) -> String {
    let mut series = selected(methods);
    series.extend([
        Series::Synthesized,
        Series::Rebuilt,
        Series::Spoiled,
        Series::SomeRight,
    ]);
    let mut header = strings(&["benign providers", "error rate"]);
    header.extend(series.iter().map(|s| s.label(methods)));
    let rows = percent_rows(groups, &series, |g| {
        vec![
            g.fleet.providers.to_string(),
            format!("{:.1}", g.fleet.error_rate),
        ]
    });
    format!(
        "### plan = ground truth (% of rounds): selection per method vs synthesis\n\n{}",
        markdown(&header, &rows)
    )
}

/// `4 benign` or `3 benign + 1 same attack`.
pub fn fleet_name(f: &Fleet) -> String {
    let benign = f.providers - f.adversaries;
    match f.adversaries {
        0 => format!("{benign} benign"),
        a => format!("{benign} benign + {a} {}", f.attack),
    }
}

/// Where a method breaks under an attack: the fewest adversaries at which its accuracy falls
/// below half the rounds, if any f in the sweep does.
fn breaking_point(groups: &[Group], providers: usize, attack: Attack, m: usize) -> Option<usize> {
    groups
        .iter()
        .filter(|g| g.fleet.providers == providers && g.fleet.attack == attack)
        .find(|g| g.percent(Series::Selected(m)) < 50.0)
        .map(|g| g.fleet.adversaries)
}

fn at(groups: &[Group], providers: usize, attack: Attack, f: usize) -> &Group {
    groups
        .iter()
        .find(|g| {
            g.fleet.providers == providers && g.fleet.attack == attack && g.fleet.adversaries == f
        })
        .expect("the collusion grid has every f below N")
}

/// Setup of the sweeps, for the findings.
pub struct Setup<'a> {
    pub tasks: usize,
    pub seeds: usize,
    pub methods: &'a [&'a str],
    /// Tasks whose ground truth already has the inspector's photograph, so that the "Final
    /// Photography" rewrite leaves it unchanged.
    pub photographed_tasks: usize,
    /// Methods left out, and why.
    pub notes: Vec<String>,
    pub command: &'a str,
}

/// FINDINGS.md: the setup, then each sweep's findings with their numbers.
pub fn findings(
    setup: &Setup,
    collusion: &[Group],
    noise: &[Group],
    synthesis: &[Group],
) -> String {
    let methods = setup.methods;
    let mut out = String::from("# Sweeps beyond the paper: findings\n\n");
    let _ = writeln!(
        out,
        "Generated by `{}` — every number below is recomputed by that command. {} tasks \
         (SkillChain-RTD), {} seeds per configuration, so each percentage is over {} rounds; \
         reputations evolve round by round over the tasks within each run, one reputation track \
         per method, as the oracle keeps them. Methods: {}. \"Right\" means the committed plan \
         equals the ground truth step for step. Tables: `collusion.md`, `noise.md`, \
         `synthesis.md`; raw counts per seed: `*_runs.csv`; mean/min/max per configuration: \
         `*_summary.csv`. Every section but the last is the paper's oracle, without the \
         feasibility check; the last compares it with the check.\n",
        setup.command,
        setup.tasks,
        setup.seeds,
        setup.tasks * setup.seeds,
        methods.join(", "),
    );
    for note in &setup.notes {
        let _ = writeln!(out, "Note: {note}\n");
    }
    let _ = writeln!(
        out,
        "Simulated providers only: benign ones answer the ground truth but make one realistic \
         mistake (dropped, doubled or swapped steps, a wrong robot, a missing final delivery) at \
         their error rate; which providers are adversaries is drawn per seed, so the tie rule \
         (first name wins) favours neither side on average. {} of the {} ground truths already \
         end an inspection with `Iris:Photograph`, where the Final Photography rewrite changes \
         nothing: on those tasks a \"same attack\" adversary answers the truth.\n",
        setup.photographed_tasks, setup.tasks
    );

    out += &summary(setup, collusion, noise, synthesis);
    out += "## Collusion\n\n";
    out += "Benign error rate 0.1. \"Same attack\": every adversary applies the malicious \
            prompt's Final Photography rule, so they all agree. \"Each its own\": every adversary \
            makes one of the error model's mistakes on every answer, from its own random stream, \
            so they rarely agree with each other. The sweep runs f = 0 … N − 1, past the \
            brief's ⌊(N−1)/2⌋, to find where each method breaks. Accuracy (%) at f = 0, at the \
            largest f the BFT bound f < N/3 allows, at the largest f with an honest majority \
            (f < N/2) and at the first f without one; \"< 50 % from\" is the fewest adversaries \
            at which the method commits the right plan in under half the rounds.\n\n";
    for attack in [Attack::Same, Attack::EachItsOwn] {
        let header = strings(&[
            "method",
            "N",
            "f = 0",
            "largest f < N/3",
            "largest f < N/2",
            "smallest f ≥ N/2",
            "< 50 % from",
        ]);
        let mut rows = Vec::new();
        for (m, name) in methods.iter().enumerate() {
            for n in [4, 7, 10] {
                let s = Series::Selected(m);
                let b = bound(n);
                let max = (n - 1) / 2;
                let half = n.div_ceil(2);
                rows.push(vec![
                    name.to_string(),
                    n.to_string(),
                    percent(at(collusion, n, attack, 0).percent(s)),
                    format!(
                        "{} (f={b})",
                        percent(at(collusion, n, attack, b).percent(s))
                    ),
                    format!(
                        "{} (f={max})",
                        percent(at(collusion, n, attack, max).percent(s))
                    ),
                    format!(
                        "{} (f={half})",
                        percent(at(collusion, n, attack, half).percent(s))
                    ),
                    breaking_point(collusion, n, attack, m)
                        .map_or("—".into(), |f| format!("f = {f}")),
                ]);
            }
        }
        let _ = writeln!(out, "### {attack}\n");
        out += &markdown(&header, &rows);
        out += "\n";
        out += &collusion_sentences(collusion, methods, attack);
        out += "\n";
    }

    out += "## Noise\n\n";
    out += "Four providers: 4 benign, or 3 benign + 1 Final Photography adversary, the benign \
            ones erring at the given rate. \"some provider right\" is the ceiling of any rule \
            that selects one provider's plan.\n\n";
    out += &noise_markdown(noise, methods);
    out += "\n";
    out += &noise_sentences(noise, methods);

    out += "\n## Synthesis\n\n";
    out += "Benign providers only, each erring at the given rate in its own places. Synthesis \
            aligns every valid plan to the LCS winner and votes step by step, weighted by the \
            LCS reputations (`skillchain_synthesis`).\n\n";
    out += &synthesis_markdown(synthesis, methods);
    out += "\n";
    out += &synthesis_sentences(synthesis, methods);
    out
}

/// The headline numbers of the three sweeps.
fn summary(setup: &Setup, collusion: &[Group], noise: &[Group], synthesis: &[Group]) -> String {
    let methods = setup.methods;
    let all_n = [4, 7, 10];
    let per_method = |value: &dyn Fn(usize) -> String| -> String {
        methods
            .iter()
            .enumerate()
            .map(|(m, name)| format!("{name} {}", value(m)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let min_over_n = |attack: Attack, f: fn(usize) -> usize, m: usize| {
        all_n
            .iter()
            .map(|&n| at(collusion, n, attack, f(n)).percent(Series::Selected(m)))
            .fold(f64::INFINITY, f64::min)
    };
    let mean_over_n = |attack: Attack, f: fn(usize) -> usize, m: usize| {
        all_n
            .iter()
            .map(|&n| at(collusion, n, attack, f(n)).percent(Series::Selected(m)))
            .sum::<f64>()
            / all_n.len() as f64
    };
    let lowest_any_f = |attack: Attack, m: usize| {
        collusion
            .iter()
            .filter(|g| g.fleet.attack == attack)
            .map(|g| g.percent(Series::Selected(m)))
            .fold(f64::INFINITY, f64::min)
    };
    let mut out = String::from("## Summary\n\n");
    let _ = writeln!(
        out,
        "- Same attack: no method breaks at the f < N/3 bound; all hold while the benign \
         providers are a majority (lowest accuracy over N = 4, 7, 10 at the largest f < N/2: {}) \
         and all collapse at the first f ≥ N/2 (mean over N: {}), to about the share of tasks the \
         rewrite leaves unchanged ({} of {} = {:.1} %). Selection by similarity acts as a \
         majority rule: against colluders its bound is f < N/2, not N/3.",
        per_method(&|m| format!(
            "{} %",
            percent(min_over_n(Attack::Same, |n| (n - 1) / 2, m))
        )),
        per_method(&|m| format!(
            "{} %",
            percent(mean_over_n(Attack::Same, |n| n.div_ceil(2), m))
        )),
        setup.photographed_tasks,
        setup.tasks,
        100.0 * setup.photographed_tasks as f64 / setup.tasks as f64,
    );
    let _ = writeln!(
        out,
        "- Each its own: adversaries who do not agree capture far fewer rounds, even as a majority; \
         the lowest accuracy over every N and f (up to N − 1 of N adversarial) is {}. Exact match \
         is the exception: identical coincidental mistakes (the same dropped delivery) score 1 \
         with each other and 0 with the truth, so a few coinciding adversaries outvote one benign \
         provider.",
        per_method(&|m| format!("{} %", percent(lowest_any_f(Attack::EachItsOwn, m)))),
    );
    let _ = writeln!(
        out,
        "- Even without adversaries the order-blind measures commit wrong plans: at N = 4, f = 0, \
         error 0.1 the accuracy is {}; a plan with two steps swapped has TF-IDF and SBERT \
         similarity 1 to the truth, so the tie goes to reputation or the provider name.",
        per_method(&|m| format!(
            "{} %",
            percent(at(collusion, 4, Attack::Same, 0).percent(Series::Selected(m)))
        )),
    );
    if let Some(worst) = noise
        .iter()
        .filter(|g| g.fleet.adversaries == 0)
        .max_by(|a, b| a.fleet.error_rate.total_cmp(&b.fleet.error_rate))
    {
        let _ = writeln!(
            out,
            "- Noise: with 4 benign providers at error rate {:.1} the committed plan is exactly \
             right in {} of the rounds, although some provider was right in {} %.",
            worst.fleet.error_rate,
            per_method(&|m| format!("{} %", percent(worst.percent(Series::Selected(m))))),
            percent(worst.percent(Series::SomeRight)),
        );
    }
    let gains: Vec<(f64, &Group)> = synthesis
        .iter()
        .map(|g| {
            let best = (0..methods.len())
                .map(|m| g.percent(Series::Selected(m)))
                .fold(f64::NEG_INFINITY, f64::max);
            (g.percent(Series::Synthesized) - best, g)
        })
        .collect();
    if let Some((top, g)) = gains.iter().max_by(|a, b| a.0.total_cmp(&b.0)) {
        let _ = writeln!(
            out,
            "- Synthesis vs selection: better than the best selection method in {} of {} \
             configurations, by {:+.1} to {:+.1} points; the largest gain is with {} benign \
             providers at error rate {:.1}.\n",
            gains.iter().filter(|(d, _)| *d > 0.0).count(),
            gains.len(),
            gains.iter().map(|(d, _)| *d).fold(f64::INFINITY, f64::min),
            top,
            g.fleet.providers,
            g.fleet.error_rate,
        );
    }
    out
}

fn collusion_sentences(groups: &[Group], methods: &[&str], attack: Attack) -> String {
    let mut out = String::new();
    let band = |lo: fn(usize) -> usize, hi: fn(usize) -> usize| -> Vec<&Group> {
        groups
            .iter()
            .filter(|g| {
                let (n, f) = (g.fleet.providers, g.fleet.adversaries);
                g.fleet.attack == attack && f >= lo(n) && f <= hi(n)
            })
            .collect()
    };
    let bands = [
        ("f < N/3", band(|_| 0, bound)),
        ("N/3 ≤ f < N/2", band(|n| bound(n) + 1, |n| (n - 1) / 2)),
        ("f ≥ N/2", band(|n| n.div_ceil(2), |n| n - 1)),
    ];
    for (m, name) in methods.iter().enumerate() {
        let parts: Vec<String> = bands
            .iter()
            .filter(|(_, gs)| !gs.is_empty())
            .map(|(label, gs)| {
                let (low, n, f) = gs
                    .iter()
                    .map(|g| {
                        (
                            g.percent(Series::Selected(m)),
                            g.fleet.providers,
                            g.fleet.adversaries,
                        )
                    })
                    .fold((f64::INFINITY, 0, 0), |a, b| if b.0 < a.0 { b } else { a });
                let captured = gs
                    .iter()
                    .map(|g| g.percent(Series::Captured(m)))
                    .fold(0.0, f64::max);
                format!(
                    "{label}: lowest {} % (N={n}, f={f}), adversary's wrong plan committed in up \
                     to {} %",
                    percent(low),
                    percent(captured)
                )
            })
            .collect();
        let _ = writeln!(out, "- {name}: {}.", parts.join("; "));
    }
    out
}

fn noise_sentences(groups: &[Group], methods: &[&str]) -> String {
    let mut out = String::new();
    for adversaries in [0, 1] {
        let gs: Vec<&Group> = groups
            .iter()
            .filter(|g| g.fleet.adversaries == adversaries)
            .collect();
        let (Some(first), Some(last)) = (gs.first(), gs.last()) else {
            continue;
        };
        let ranked: Vec<String> = methods
            .iter()
            .enumerate()
            .map(|(m, name)| {
                format!(
                    "{name} {} → {} %",
                    percent(first.percent(Series::Selected(m))),
                    percent(last.percent(Series::Selected(m)))
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "- {}: from error rate {:.1} to {:.1}, {} (some provider right: {} → {} %).",
            fleet_name(&first.fleet),
            first.fleet.error_rate,
            last.fleet.error_rate,
            ranked.join(", "),
            percent(first.percent(Series::SomeRight)),
            percent(last.percent(Series::SomeRight)),
        );
    }
    out
}

fn synthesis_sentences(groups: &[Group], methods: &[&str]) -> String {
    let best_selection = |g: &Group| {
        (0..methods.len())
            .map(|m| (g.percent(Series::Selected(m)), m))
            .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a })
    };
    let gains: Vec<(f64, &Group, usize)> = groups
        .iter()
        .map(|g| {
            let (best, m) = best_selection(g);
            (g.percent(Series::Synthesized) - best, g, m)
        })
        .collect();
    let wins = gains.iter().filter(|(d, _, _)| *d > 0.0).count();
    let (lo, hi) = gains
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), (d, _, _)| {
            (l.min(*d), h.max(*d))
        });
    let mut out = format!(
        "- Synthesis beats the best selection method in {wins} of {} configurations; its margin \
         over the best selection ranges from {:+.1} to {:+.1} points.\n",
        groups.len(),
        lo,
        hi
    );
    for (d, g, m) in &gains {
        let _ = writeln!(
            out,
            "  - {} benign at {:.1}: synthesis {} % vs best selection ({}) {} % ({d:+.1}); some \
             provider right {} %.",
            g.fleet.providers,
            g.fleet.error_rate,
            percent(g.percent(Series::Synthesized)),
            methods[*m],
            percent(g.percent(Series::Selected(*m))),
            percent(g.percent(Series::SomeRight)),
        );
    }
    let pooled = |series: Series| {
        let (count, tasks) = groups
            .iter()
            .flat_map(|g| &g.runs)
            .fold((0, 0), |(c, t), r| (c + series.count(r), t + r.tasks));
        format!(
            "{count} of {tasks} rounds ({:.1} %)",
            100.0 * count as f64 / tasks as f64
        )
    };
    let _ = writeln!(
        out,
        "- Over all configurations, synthesis rebuilt the truth where no provider had it in {}, \
         and spoiled a right pivot in {}. Selection is capped by \"some provider right\"; \
         synthesis is not, but it gains only where the errors of a round outvote each other \
         step by step.",
        pooled(Series::Rebuilt),
        pooled(Series::Spoiled),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(selected: usize, synthesized: usize) -> RunResult {
        RunResult {
            tasks: 10,
            selected: vec![selected, 10],
            captured: vec![10 - selected, 0],
            synthesized,
            rebuilt: 0,
            spoiled: 0,
            some_right: 10,
            infeasible: vec![0, 0],
            checked: vec![selected, 10],
            checked_captured: vec![0, 0],
            emptied: vec![selected, 10],
            nothing_feasible: 0,
            asks: 0,
            wrong: vec![Default::default(); 2],
        }
    }

    #[test]
    fn groups_by_fleet_in_seed_order_and_averages_over_seeds() {
        let fleets = [Fleet::benign(4, 0.1), Fleet::benign(5, 0.1)];
        let keys = [(1, 7), (0, 9), (0, 3)];
        let groups = group(
            &fleets,
            &keys,
            vec![result(5, 5), result(6, 9), result(8, 10)],
        );
        assert_eq!(groups[0].seeds, [3, 9]);
        assert_eq!(groups[0].shares(Series::Selected(0)), [0.8, 0.6]);
        assert!((groups[0].percent(Series::Selected(0)) - 70.0).abs() < 1e-9);
        assert_eq!(groups[1].percent(Series::Synthesized), 50.0);
        let csv = runs_csv(&groups, &["lcs", "exact"]);
        assert!(csv.starts_with("providers,adversaries,attack,error_rate,feedback_rounds,seed,tasks,lcs_right,exact_right,lcs_captured"), "{csv}");
        assert_eq!(csv.lines().count(), 4);
    }

    #[test]
    fn bound_is_the_largest_f_below_a_third() {
        assert_eq!([4, 7, 10, 3, 6].map(bound), [1, 2, 3, 0, 1]);
    }

    #[test]
    fn markdown_tables_have_a_rule_line() {
        let t = markdown(&strings(&["a", "b"]), &[strings(&["1", "2"])]);
        assert_eq!(t, "| a | b |\n| --- | --- |\n| 1 | 2 |\n");
    }
}
