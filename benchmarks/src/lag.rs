//! The lag sweep's tables and findings: what it costs the oracle as deployed (LCS, with the
//! feasibility check) to weigh answers with a reputation epoch's snapshot, as the chaincode does
//! so that plans of one block do not collide, rather than with every round before.

use crate::report::{csv, fleet_name, markdown, strings, Group, Series};
use crate::sweep::{Attack, Lag, LAGS, LAG_PASSES};
use skillchain_api::reputation::DEFAULT_EPOCH_ROUNDS;

/// LCS, the lag sweep's one method, with the check: right, and captured by an adversary.
const RIGHT: Series = Series::Checked(0);
const CAPTURED: Series = Series::CheckedCaptured(0);

/// The groups of one fleet, one per lag in [`LAGS`]' order (as `lag_grid` lists them).
fn by_fleet(groups: &[Group]) -> impl Iterator<Item = &[Group]> {
    groups.chunks(LAGS.len())
}

fn lag_label(lag: Lag) -> String {
    match lag {
        Lag::None => "none".into(),
        Lag::Epochs(rounds) => format!("epoch {rounds}"),
    }
}

/// Every run, one row each.
pub fn lag_runs_csv(groups: &[Group]) -> String {
    let header = strings(&[
        "providers",
        "adversaries",
        "attack",
        "error_rate",
        "lag_epoch_rounds",
        "seed",
        "rounds",
        "lcs_checked_right",
        "lcs_checked_captured",
    ]);
    let mut rows = Vec::new();
    for g in groups {
        let f = &g.fleet;
        let epoch = match f.lag {
            Lag::None => "0".to_string(),
            Lag::Epochs(rounds) => rounds.to_string(),
        };
        for (seed, r) in g.seeds.iter().zip(&g.runs) {
            rows.push(vec![
                f.providers.to_string(),
                f.adversaries.to_string(),
                f.attack.to_string(),
                f.error_rate.to_string(),
                epoch.clone(),
                seed.to_string(),
                r.tasks.to_string(),
                r.checked[0].to_string(),
                r.checked_captured[0].to_string(),
            ]);
        }
    }
    csv(&header, &rows)
}

/// One table row per fleet: its right (and captured) share at each lag.
fn rows(fleets: &[&[Group]], with_error_rate: bool) -> Vec<Vec<String>> {
    fleets
        .iter()
        .map(|lags| {
            let mut row = vec![fleet_name(&lags[0].fleet)];
            if with_error_rate {
                row.push(format!("{:.1}", lags[0].fleet.error_rate));
            }
            row.extend(
                lags.iter()
                    .map(|g| format!("{:.1} ({:.1})", g.percent(RIGHT), g.percent(CAPTURED))),
            );
            row
        })
        .collect()
}

fn header(first: &[&str]) -> Vec<String> {
    let mut header: Vec<String> = first.iter().map(|s| s.to_string()).collect();
    header.extend(LAGS.iter().map(|&l| lag_label(l)));
    header
}

/// `lag.md`: for each collusion attack and for the noise fleets, right % (captured %) at each
/// lag; `collusion` and `noise` are the two lag sweeps' groups.
pub fn lag_markdown(collusion: &[Group], noise: &[Group]) -> String {
    let mut out = format!(
        "# Reputation lag\n\nThe oracle as deployed (LCS, with the feasibility check) when a round weighs the answers with the reputations of every round before it (\"none\", the paper's oracle) and when it weighs them with a reputation epoch's snapshot, as the chaincode does (`skillchain_api::reputation`): epochs of 1, 10 and 100 rounds, a round of epoch e weighing with every round of the epochs before e − 1 (one to two epochs behind). {LAG_PASSES} passes over the tasks, the providers' streams going on, so each run is {LAG_PASSES} times the tasks' rounds. Each cell: rounds whose committed plan is the ground truth, % (in brackets: an adversary's wrong plan, %).\n\n"
    );
    for attack in [Attack::Same, Attack::EachItsOwn] {
        let fleets: Vec<&[Group]> = by_fleet(collusion)
            .filter(|lags| lags[0].fleet.attack == attack)
            .collect();
        out += &format!(
            "## Collusion, {attack} (benign error rate 0.1)\n\n{}\n",
            markdown(&header(&["fleet"]), &rows(&fleets, false))
        );
    }
    let fleets: Vec<&[Group]> = by_fleet(noise).collect();
    out += &format!(
        "## Noise (4 providers)\n\n{}\n",
        markdown(
            &header(&["fleet", "benign error rate"]),
            &rows(&fleets, true)
        )
    );
    out
}

/// The lag section of FINDINGS.md: what each epoch length costs on average and at worst, and
/// why the default epoch is what it is.
pub fn lag_findings(collusion: &[Group], noise: &[Group]) -> String {
    let fleets: Vec<&[Group]> = by_fleet(collusion).chain(by_fleet(noise)).collect();
    let mut lines = Vec::new();
    for (i, &lag) in LAGS.iter().enumerate().skip(1) {
        let drops: Vec<(f64, &Group)> = fleets
            .iter()
            .map(|lags| (lags[0].percent(RIGHT) - lags[i].percent(RIGHT), &lags[0]))
            .collect();
        let mean = drops.iter().map(|(d, _)| d).sum::<f64>() / drops.len() as f64;
        let (worst, at) = drops
            .iter()
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .expect("the lag sweeps have fleets");
        lines.push(format!(
            "- {}: {mean:.1} points fewer right rounds than weighing with every round before, on average over the {} fleets; at most {worst:.1} ({}, error rate {:.1}).",
            lag_label(lag),
            fleets.len(),
            fleet_name(&at.fleet),
            at.fleet.error_rate
        ));
    }
    format!(
        "## Reputation lag\n\nThe chaincode weighs each round with a reputation epoch's snapshot, so that concurrent plans do not collide (`lag.md`). What that costs the oracle as deployed (LCS, checked), over {LAG_PASSES} passes of the tasks:\n\n{}\n\nThe default epoch is {DEFAULT_EPOCH_ROUNDS} rounds (`SetReputationEpoch` changes it): an epoch of 1 folds after every round, a fold and a conflict wave per plan; one of 100 leaves the first 200 rounds of a channel weighed with the initial reputations.\n",
        lines.join("\n")
    )
}
