//! The sweeps' charts (PNG and SVG through `skillchain-report`): accuracy against the number of
//! adversaries, against the benign error rate, and synthesis against selection.

use crate::report::{bound, fleet_name, Group, Series};
use crate::sweep::Attack;
use skillchain_report::{line_chart_row, Axes, ChartError, Series as Line, Written};
use std::path::Path;

/// Accuracy (%) of `series` over the groups, against `x`.
fn line(groups: &[&Group], name: String, series: Series, x: impl Fn(&Group) -> f64) -> Line {
    Line::new(
        name,
        groups.iter().map(|g| (x(g), g.percent(series))).collect(),
    )
}

/// A line per selection method (`label` names each), then one per `extra` series, over the
/// groups against `x`.
fn accuracy_lines(
    groups: &[&Group],
    methods: &[&str],
    label: &dyn Fn(&str) -> String,
    extra: &[(&str, Series)],
    x: &dyn Fn(&Group) -> f64,
) -> Vec<Line> {
    let selected = (0..methods.len()).map(|m| (label(methods[m]), Series::Selected(m)));
    let extra = extra
        .iter()
        .map(|(name, series)| (name.to_string(), *series));
    selected
        .chain(extra)
        .map(|(name, series)| line(groups, name, series, x))
        .collect()
}

/// The groups `keep` keeps, in order.
fn groups_where(groups: &[Group], keep: impl Fn(&Group) -> bool) -> Vec<&Group> {
    groups.iter().filter(|g| keep(g)).collect()
}

/// The benign error rate of a group's fleet: the x of the noise and synthesis charts.
fn error_rate(g: &Group) -> f64 {
    g.fleet.error_rate
}

fn accuracy_axes(title: String, x_label: &str) -> Axes {
    Axes::new(
        title,
        x_label,
        "committed plan = ground truth (% of rounds)",
    )
    .with_y_range(0.0, 100.0)
}

/// Draws every chart into `dir`: `collusion_same_attack`, `collusion_each_its_own`, `noise` and
/// `synthesis`, each as PNG and SVG.
pub fn draw_all(
    dir: &Path,
    methods: &[&str],
    collusion: &[Group],
    noise: &[Group],
    synthesis: &[Group],
) -> Result<Vec<Written>, ChartError> {
    let mut written = Vec::new();
    for (attack, stem) in [
        (Attack::Same, "collusion_same_attack"),
        (Attack::EachItsOwn, "collusion_each_its_own"),
    ] {
        let panels: Vec<(Axes, Vec<Line>)> = [4, 7, 10]
            .into_iter()
            .map(|n| {
                let gs = groups_where(collusion, |g| {
                    g.fleet.providers == n && g.fleet.attack == attack
                });
                let adversaries = |g: &Group| g.fleet.adversaries as f64;
                let named = |m: &str| m.to_string();
                let lines = accuracy_lines(&gs, methods, &named, &[], &adversaries);
                let title = format!(
                    "N = {n} (f < N/3 up to f = {}, f < N/2 up to f = {})",
                    bound(n),
                    (n - 1) / 2
                );
                (accuracy_axes(title, "adversaries f"), lines)
            })
            .collect();
        written.push(line_chart_row(
            &dir.join(stem),
            &format!("Collusion, {attack}: accuracy of the committed plan (benign error 0.1)"),
            &panels,
        )?);
    }

    let panels: Vec<(Axes, Vec<Line>)> = [0, 1]
        .into_iter()
        .filter_map(|adversaries| {
            let gs = groups_where(noise, |g| g.fleet.adversaries == adversaries);
            let first = gs.first()?;
            let named = |m: &str| m.to_string();
            let extra = [("some provider right", Series::SomeRight)];
            let lines = accuracy_lines(&gs, methods, &named, &extra, &error_rate);
            Some((
                accuracy_axes(fleet_name(&first.fleet), "benign error rate"),
                lines,
            ))
        })
        .collect();
    written.push(line_chart_row(
        &dir.join("noise"),
        "Noise: accuracy of the committed plan against the benign error rate",
        &panels,
    )?);

    let panels: Vec<(Axes, Vec<Line>)> = [4, 5, 7]
        .into_iter()
        .map(|n| {
            let gs = groups_where(synthesis, |g| g.fleet.providers == n);
            let named = |m: &str| format!("select by {m}");
            let extra = [
                ("synthesis", Series::Synthesized),
                ("some provider right", Series::SomeRight),
            ];
            let lines = accuracy_lines(&gs, methods, &named, &extra, &error_rate);
            (
                accuracy_axes(format!("{n} benign providers"), "benign error rate"),
                lines,
            )
        })
        .collect();
    written.push(line_chart_row(
        &dir.join("synthesis"),
        "Synthesis (ROVER-style vote around the LCS winner) against selecting one plan",
        &panels,
    )?);
    Ok(written)
}
