//! The live demo's closing report: the tables on stdout and the report folder (`summary.md`,
//! with every committed plan in words, `requests.csv`, the plots), read from the ledger through
//! the typed contract API once every intent has ended. It writes nothing to the ledger; a run with jobs that did not complete
//! still writes the whole report and then ends with [`Incomplete`].

use crate::live::{Incomplete, Source, Tracked};
use crate::methods::Tally;
use crate::steps::Steps;
use anyhow::Result;
use skillchain_api::report::{Selection, VerifiedRound};
use skillchain_client::contracts::{Chaincodes, OracleApi, PlannerApi};
use skillchain_client::FabricClient;
use skillchain_commands::render;
use skillchain_plan::{Catalog, Conditions, Hundredths, Reputation};
use skillchain_plan_words::plan_text_in_words;
use skillchain_sim::PlanningMethod;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

/// What the report reads off the ledger for the intents of a run.
#[derive(Default)]
struct Collected {
    rows: Vec<[String; 9]>,
    /// Each provider's reputation after each request, as (request number, value).
    reputations: BTreeMap<String, Vec<(f64, f64)>>,
    /// Each provider's running mean over the rounds so far.
    running: BTreeMap<String, Reputation>,
    /// Each provider's answer times, in seconds.
    latencies: BTreeMap<String, Vec<f64>>,
    first_round: Option<VerifiedRound>,
    /// Each committed plan, with its intent's number.
    plans: Vec<(usize, String)>,
    /// The rounds of the intents the stand-ins planned themselves, for their methods' tally.
    planned_rounds: Vec<(usize, String, VerifiedRound)>,
    /// Plans equal to the ground truth, of the intents that have one.
    right: usize,
    known: usize,
    completed: usize,
    failures: Vec<String>,
}

/// The closing tables on stdout and the report folder: summary.md, requests.csv and the plots.
pub(crate) async fn report(
    repo: &Path,
    user: &FabricClient,
    tracked: &[Tracked],
    methods: &BTreeMap<String, PlanningMethod>,
    live: &Path,
    steps: &Steps,
) -> Result<()> {
    let chaincodes = Chaincodes::default();
    let oracle = OracleApi::new(Arc::new(user.clone()), &chaincodes.oracle);
    let planner = PlannerApi::new(Arc::new(user.clone()), &chaincodes.planner);
    let collected = collect(&oracle, tracked, live).await?;
    let plans = plans_in_words(
        &collected.plans,
        &planner.get_catalog().await?,
        &oracle.get_conditions().await?,
    );
    let mut rows = render::table([
        "#",
        "intent",
        "winner",
        "score",
        "plan right",
        "source",
        "steps",
        "job",
        "s",
    ]);
    for row in &collected.rows {
        rows.add_row(row.clone());
    }
    let reputation_table = render::reputations(&oracle.get_reputations().await?);
    println!("\n{rows}\n");
    println!("Reputations on the ledger:\n{reputation_table}");
    let verdict = verdict(tracked, &collected);
    println!("{verdict}");
    let tally = Tally::of(
        methods,
        collected
            .planned_rounds
            .iter()
            .map(|(n, intent, round)| (*n, intent.as_str(), round)),
    );
    let methods_summary = tally.as_ref().map_or(String::new(), |tally| {
        println!("{}", tally.summary());
        format!(
            "\n## Planning methods\n\n{}\n\n{}",
            tally.summary(),
            tally.details()
        )
    });
    let failure_summary = failures(&collected.failures);
    let who = if tracked.iter().any(|t| t.source == Source::Models) {
        "The providers are the paper's models through OpenRouter."
    } else {
        "Every provider is a stand-in (simulated, not an LLM)."
    };
    let mut md = format!("# SkillChain live demo\n\n{who} {verdict}\n\n## Intents\n\n```\n{rows}\n```\n{plans}{failure_summary}{methods_summary}\n## Reputations on the ledger\n\n```\n{reputation_table}```\n\n## Plots\n\n");
    plots(&live.join("plots"), &collected, &mut md)?;
    let _ = writeln!(
        md,
        "\nEvery intent whole, with its request id, source, status, committed plan and reason: `requests.csv`.\n\nLogs: `logs/` (install, network, the in-process services)."
    );
    let servers = crate::servers::parse_status(&crate::servers::status(repo).await?);
    let _ = write!(
        md,
        "\n## Who runs the chaincode servers\n\nEach peer org runs its own server of each chaincode, dialled only by its own peer:\n\n{}",
        crate::servers::table(&servers)
    );
    let steps = steps.table();
    let _ = write!(md, "\n## How long each step took\n\n{steps}");
    std::fs::write(live.join("summary.md"), md)?;
    println!("How long each step took:\n{steps}");
    println!("Report: {}", live.join("summary.md").display());
    if collected.completed < tracked.len() {
        return Err(Incomplete(tracked.len() - collected.completed).into());
    }
    Ok(())
}

/// Every intent's request read back, its row and what the plots need; `requests.csv` written
/// with one whole row per intent (the terminal table cuts the intent and leaves out the plan).
async fn collect(oracle: &OracleApi, tracked: &[Tracked], live: &Path) -> Result<Collected> {
    let mut c = Collected::default();
    let mut requests = csv::Writer::from_path(live.join("requests.csv"))?;
    requests.write_record(["intent", "request", "source", "status", "plan", "reason"])?;
    for (n, t) in tracked.iter().enumerate() {
        let shown = oracle.get_request_with_report(&t.id).await?;
        let steps = shown
            .request
            .plan
            .as_deref()
            .map_or(0, |p| p.split(';').count());
        let (mut winner, mut score) = (String::from("-"), String::from("-"));
        if let Some(report) = &shown.report {
            let round = &report.verified;
            if let Selection::Winner { provider, .. } = &round.selection {
                winner = provider.clone();
                if let Some(s) = round.scores.iter().find(|s| &s.provider == provider) {
                    score = format!("{:.2}", s.weighted);
                }
            }
            // The running mean of every round so far, as GetReputations counts it (a report's
            // `reputationAfter` is its epoch's snapshot plus this round only).
            for s in &round.scores {
                let mean = c.running.entry(s.provider.clone()).or_default();
                *mean = mean.record(s.row_sum);
                let value = mean.value(round.initial_reputation).as_f64();
                let points = c.reputations.entry(s.provider.clone()).or_default();
                points.push(((n + 1) as f64, value));
            }
            for a in &report.submitted.answers {
                if let Some(ms) = a.latency_ms {
                    let times = c.latencies.entry(a.provider.clone()).or_default();
                    times.push(ms as f64 / 1000.0);
                }
            }
            if t.source == Source::Planned {
                c.planned_rounds
                    .push((n + 1, t.intent.clone(), round.clone()));
            }
            c.first_round.get_or_insert_with(|| round.clone());
        }
        let plan_right = match (&t.truth, &shown.request.plan) {
            (Some(truth), Some(plan)) => {
                c.known += 1;
                c.right += usize::from(truth == plan);
                if truth == plan {
                    "yes"
                } else {
                    "NO"
                }
            }
            (Some(_), None) => {
                c.known += 1;
                "no plan"
            }
            (None, _) => "(no ground truth)",
        };
        if let Some(plan) = &shown.request.plan {
            c.plans.push((n + 1, plan.clone()));
        }
        requests.write_record([
            t.intent.as_str(),
            t.id.as_str(),
            t.source.label(),
            t.status.as_str(),
            shown.request.plan.as_deref().unwrap_or_default(),
            shown.request.fail_reason.as_deref().unwrap_or_default(),
        ])?;
        c.completed += usize::from(t.status == "COMPLETED");
        if t.status != "COMPLETED" {
            let why = match &shown.request.fail_reason {
                Some(reason) => reason.clone(),
                None if t.seconds.is_none() => format!("still {} at the end", t.status),
                None => format!("the job is {}", t.status),
            };
            c.failures.push(format!("#{} {:?}: {why}", n + 1, t.intent));
        }
        c.rows.push([
            (n + 1).to_string(),
            t.intent.chars().take(48).collect(),
            winner,
            score,
            plan_right.to_string(),
            t.source.label().to_string(),
            steps.to_string(),
            t.status.clone(),
            t.seconds.map_or("-".into(), |s| format!("{s:.1}")),
        ]);
    }
    requests.flush()?;
    Ok(c)
}

/// The run in one paragraph: jobs completed, plans right, where the answers came from.
fn verdict(tracked: &[Tracked], c: &Collected) -> String {
    let mut verdict = format!("{} of {} jobs completed", c.completed, tracked.len());
    if c.known > 0 {
        let _ = write!(
            verdict,
            "; the committed plan equals the ground truth for {} of the {} intents that have one",
            c.right, c.known
        );
    }
    verdict.push('.');
    let sources: Vec<String> = [Source::GroundTruth, Source::Planned, Source::Models]
        .iter()
        .filter_map(|source| {
            let count = tracked.iter().filter(|t| t.source == *source).count();
            (count > 0).then(|| format!("{count} {}", source.label()))
        })
        .collect();
    let _ = write!(
        verdict,
        " Answers: {} (ground truth: the stand-ins knew the benchmark's plan; planned: they planned the text, each with its method).",
        sources.join(", ")
    );
    verdict
}

/// The summary's section of the committed `plans` (each with its intent's number), each followed
/// by the plan in words over the ledger's `catalog` and `conditions` (empty if none).
fn plans_in_words(plans: &[(usize, String)], catalog: &Catalog, conditions: &Conditions) -> String {
    if plans.is_empty() {
        return String::new();
    }
    let said: Vec<String> = plans
        .iter()
        .map(|(n, plan)| {
            let words = plan_text_in_words(plan, catalog, conditions, &[])
                .unwrap_or_else(|e| e.to_string());
            format!("#{n} {plan}\nIn words: {words}")
        })
        .collect();
    format!("\n## Plans\n\n```\n{}\n```\n", said.join("\n\n"))
}

/// The intents that did not complete, on stdout and as the summary's section (empty if none).
fn failures(failures: &[String]) -> String {
    if failures.is_empty() {
        return String::new();
    }
    println!("\nDid not complete:");
    for f in failures {
        println!("  {f}");
    }
    let items: Vec<String> = failures.iter().map(|f| format!("- {f}")).collect();
    format!("\n## Did not complete\n\n{}\n", items.join("\n"))
}

/// The plots into `dir`, each named in `md`: reputations over the run, the first request's
/// similarity matrix, the providers' answer times.
fn plots(dir: &Path, c: &Collected, md: &mut String) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    if !c.reputations.is_empty() {
        let series: Vec<skillchain_report::Series> = c
            .reputations
            .iter()
            .map(|(p, points)| skillchain_report::Series::new(p.clone(), points.clone()))
            .collect();
        let axes = skillchain_report::Axes::new(
            "Reputation after each request (from the ledger's reports)",
            "request (in submission order)",
            "reputation",
        )
        .with_y_range(0.0, c.reputations.len() as f64);
        skillchain_report::line_chart(&dir.join("reputation"), &axes, &series)?;
        *md +=
            "- `plots/reputation.png` / `.svg`: each provider's reputation after each request.\n";
    }
    if let Some(round) = &c.first_round {
        let values = round
            .matrix
            .iter()
            .map(|r| r.iter().map(|h: &Hundredths| h.as_f64()).collect())
            .collect();
        let matrix = skillchain_report::Matrix::new(
            "LCS similarity, first request",
            round.providers.clone(),
            round.providers.clone(),
            values,
        )
        .with_range(0.0, 1.0);
        skillchain_report::heatmap(&dir.join("similarity_first_request"), &matrix)?;
        *md += "- `plots/similarity_first_request.png` / `.svg`: the pairwise LCS matrix of the first request.\n";
    }
    if !c.latencies.is_empty() {
        let names: Vec<String> = c.latencies.keys().cloned().collect();
        let means = c
            .latencies
            .values()
            .map(|v| v.iter().sum::<f64>() / v.len() as f64)
            .collect();
        let groups = vec![skillchain_report::Group::new("mean answer time (s)", means)];
        let axes = skillchain_report::Axes::new(
            "Mean answer time per provider (simulated latency)",
            "provider",
            "seconds",
        );
        skillchain_report::bar_chart(&dir.join("latency"), &axes, &names, &groups)?;
        *md += "- `plots/latency.png` / `.svg`: the providers' mean answer time.\n";
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_committed_plan_is_followed_by_its_words() {
        let plans = [
            (1, "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph".to_string()),
            (3, "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Measure".to_string()),
        ];
        let section = plans_in_words(
            &plans,
            &Catalog::skillchain_rtd(),
            &Conditions::skillchain_rtd(),
        );
        assert_eq!(
            section,
            format!(
                "\n## Plans\n\n```\n#1 {}\nIn words: Atlas brings the object to Vulcan; Vulcan cuts it; Atlas carries it to Iris; Iris photographs it\n\n#3 {}\nIn words: Atlas brings the object to Iris; Iris measures it\n```\n",
                plans[0].1, plans[1].1
            )
        );
        assert_eq!(
            plans_in_words(&[], &Catalog::skillchain_rtd(), &Conditions::default()),
            ""
        );
    }
}
