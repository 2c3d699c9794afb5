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
                let gs: Vec<&Group> = collusion
                    .iter()
                    .filter(|g| g.fleet.providers == n && g.fleet.attack == attack)
                    .collect();
                let adversaries = |g: &Group| g.fleet.adversaries as f64;
                let lines = (0..methods.len())
                    .map(|m| line(&gs, methods[m].into(), Series::Selected(m), adversaries))
                    .collect();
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
            let gs: Vec<&Group> = noise
                .iter()
                .filter(|g| g.fleet.adversaries == adversaries)
                .collect();
            let first = gs.first()?;
            let rate = |g: &Group| g.fleet.error_rate;
            let mut lines: Vec<Line> = (0..methods.len())
                .map(|m| line(&gs, methods[m].into(), Series::Selected(m), rate))
                .collect();
            lines.push(line(
                &gs,
                "some provider right".into(),
                Series::SomeRight,
                rate,
            ));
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
            let gs: Vec<&Group> = synthesis
                .iter()
                .filter(|g| g.fleet.providers == n)
                .collect();
            let rate = |g: &Group| g.fleet.error_rate;
            let mut lines: Vec<Line> = (0..methods.len())
                .map(|m| {
                    line(
                        &gs,
                        format!("select by {}", methods[m]),
                        Series::Selected(m),
                        rate,
                    )
                })
                .collect();
            lines.push(line(&gs, "synthesis".into(), Series::Synthesized, rate));
            lines.push(line(
                &gs,
                "some provider right".into(),
                Series::SomeRight,
                rate,
            ));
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
