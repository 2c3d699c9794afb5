//! The console's charts as inline SVG drawn on the server: the similarity matrix as a heatmap,
//! a job as a timeline with one lane per robot instance, and the reputations over the rounds.

use crate::html::esc;
use crate::model::RoundPoint;
use skillchain_api::planner::{AttemptOutcome, Job};
use skillchain_api::time::Timestamp;
use skillchain_plan::Hundredths;
use std::fmt::Write;

/// Colours of the providers' lines, in the order of their names.
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
];

pub fn colour(index: usize) -> &'static str {
    PALETTE[index % PALETTE.len()]
}

/// White to dark blue as a similarity goes from 0 to 1.
fn heat(value: Hundredths) -> String {
    let t = (value.0.min(100) as f64) / 100.0;
    let mix = |from: f64, to: f64| (from + (to - from) * t).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(247.0, 8.0),
        mix(251.0, 48.0),
        mix(255.0, 107.0)
    )
}

/// The pairwise similarities, one row and column per provider, each cell with its value.
pub fn heatmap(providers: &[String], matrix: &[Vec<Hundredths>], winner: Option<&str>) -> String {
    const CELL: usize = 64;
    const LEFT: usize = 150;
    const TOP: usize = 40;
    let n = providers.len();
    let (width, height) = (LEFT + CELL * n + 10, TOP + CELL * n + 10);
    let mut svg = format!(
        r#"<svg id="heatmap" class="chart" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" role="img" aria-label="similarity matrix">"#
    );
    for (j, name) in providers.iter().enumerate() {
        let x = LEFT + CELL * j + CELL / 2;
        let _ = write!(
            svg,
            r#"<text x="{x}" y="{}" text-anchor="middle" class="label">{}</text>"#,
            TOP - 10,
            esc(&short(name, 10))
        );
    }
    for (i, name) in providers.iter().enumerate() {
        let y = TOP + CELL * i;
        let class = if winner == Some(name.as_str()) {
            "label winner"
        } else {
            "label"
        };
        let _ = write!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="end" class="{class}">{}</text>"#,
            LEFT - 8,
            y + CELL / 2 + 5,
            esc(&short(name, 18))
        );
        for (j, other) in providers.iter().enumerate() {
            let value = matrix
                .get(i)
                .and_then(|row| row.get(j))
                .copied()
                .unwrap_or(Hundredths::ZERO);
            let x = LEFT + CELL * j;
            let ink = if value.0 > 60 { "#fff" } else { "#111" };
            let _ = write!(
                svg,
                r#"<rect x="{x}" y="{y}" width="{CELL}" height="{CELL}" fill="{}" stroke="white"><title>{} vs {}: {value}</title></rect><text x="{}" y="{}" text-anchor="middle" fill="{ink}" class="cell">{value}</text>"#,
                heat(value),
                esc(name),
                esc(other),
                x + CELL / 2,
                y + CELL / 2 + 5
            );
        }
    }
    svg + "</svg>"
}

fn short(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        text.to_string()
    } else {
        text.chars().take(max - 1).collect::<String>() + "…"
    }
}

/// Seconds from `from` to `to` (negative when `to` is earlier).
fn seconds(from: Timestamp, to: Timestamp) -> f64 {
    (to.seconds - from.seconds) as f64 + (f64::from(to.nanos) - f64::from(from.nanos)) / 1e9
}

/// A tick step that gives about six ticks over `span` seconds.
fn tick_step(span: f64) -> f64 {
    [
        0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 60.0, 120.0, 300.0, 600.0, 1800.0, 3600.0,
    ]
    .into_iter()
    .find(|s| span / s <= 8.0)
    .unwrap_or((span / 6.0).ceil())
}

/// The job's attempts on a time axis from the job's creation: one lane per robot instance that
/// had a step, a bar per attempt coloured by how it ended (still running: up to `now`).
pub fn timeline(job: &Job, now: Timestamp) -> String {
    const LANE: usize = 34;
    const LEFT: usize = 110;
    const PLOT: f64 = 720.0;
    let mut lanes: Vec<&str> = Vec::new();
    for attempt in job.steps.iter().flat_map(|s| &s.attempts) {
        if !lanes.contains(&attempt.robot_id.as_str()) {
            lanes.push(&attempt.robot_id);
        }
    }
    let start = job.created_at;
    let end = job.finished_at.unwrap_or(now);
    let span = seconds(start, end).max(1.0);
    let x = |t: Timestamp| LEFT as f64 + seconds(start, t).clamp(0.0, span) / span * PLOT;
    let height = 30 + LANE * lanes.len().max(1) + 24;
    let width = LEFT + PLOT as usize + 20;
    let mut svg = format!(
        r#"<svg id="timeline" class="chart" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" role="img" aria-label="job timeline">"#
    );
    for (i, robot) in lanes.iter().enumerate() {
        let y = 20 + LANE * i;
        let _ = write!(
            svg,
            r##"<rect x="{LEFT}" y="{y}" width="{PLOT}" height="{}" fill="#f4f4f4"/><text x="{}" y="{}" text-anchor="end" class="label">{}</text>"##,
            LANE - 6,
            LEFT - 8,
            y + LANE / 2 + 2,
            esc(robot)
        );
    }
    for step in &job.steps {
        for attempt in &step.attempts {
            let lane = lanes
                .iter()
                .position(|r| *r == attempt.robot_id)
                .unwrap_or_default();
            let y = 20 + LANE * lane;
            let (from, to) = (x(attempt.assigned_at), x(attempt.ended_at.unwrap_or(end)));
            let (fill, state) = match attempt.outcome {
                Some(AttemptOutcome::Completed) => ("#2ca02c", "completed"),
                Some(AttemptOutcome::Failed) => ("#d62728", "failed"),
                Some(AttemptOutcome::Expired) => ("#ff7f0e", "expired"),
                Some(AttemptOutcome::Withdrawn) => ("#7f7f7f", "withdrawn"),
                None => ("#1f77b4", "running"),
            };
            let _ = write!(
                svg,
                r#"<rect class="attempt {state}" x="{from:.1}" y="{}" width="{:.1}" height="{}" fill="{fill}" rx="3"><title>step {} {}:{} on {}: {state}, {:.1} s</title></rect><text x="{:.1}" y="{}" class="bar">{}</text>"#,
                y + 2,
                (to - from).max(2.0),
                LANE - 10,
                step.index,
                esc(&step.robot_type),
                esc(&step.skill),
                esc(&attempt.robot_id),
                seconds(attempt.assigned_at, attempt.ended_at.unwrap_or(end)),
                from + 3.0,
                y + LANE / 2 + 2,
                step.index
            );
        }
    }
    let axis_y = 20 + LANE * lanes.len().max(1) + 4;
    let step = tick_step(span);
    let mut t = 0.0;
    while t <= span + 1e-9 {
        let tx = LEFT as f64 + t / span * PLOT;
        let _ = write!(
            svg,
            r##"<line x1="{tx:.1}" y1="{}" x2="{tx:.1}" y2="{axis_y}" stroke="#ccc"/><text x="{tx:.1}" y="{}" text-anchor="middle" class="tick">{t} s</text>"##,
            16,
            axis_y + 14
        );
        t += step;
    }
    svg + "</svg>"
}

/// Each provider's reputation after each round (round 0: where all start), one line each.
pub fn reputation(providers: &[String], initial: f64, rounds: &[RoundPoint]) -> String {
    const LEFT: f64 = 50.0;
    const TOP: f64 = 16.0;
    const PLOT_W: f64 = 720.0;
    const PLOT_H: f64 = 260.0;
    let values = rounds.iter().flat_map(|r| r.after.values().copied());
    let (low, high) = values.fold((initial, initial), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (low, high) = ((low - 0.05).max(0.0), high + 0.05);
    let n = rounds.len().max(1) as f64;
    let x = |i: usize| LEFT + i as f64 / n * PLOT_W;
    let y = |v: f64| TOP + (high - v) / (high - low) * PLOT_H;
    let (width, height) = (LEFT + PLOT_W + 240.0, TOP + PLOT_H + 40.0);
    let mut svg = format!(
        r#"<svg id="reputation-chart" class="chart" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" role="img" aria-label="reputation over the rounds">"#
    );
    for k in 0..=4 {
        let v = low + (high - low) * f64::from(k) / 4.0;
        let _ = write!(
            svg,
            r##"<line x1="{LEFT}" y1="{0:.1}" x2="{1}" y2="{0:.1}" stroke="#e5e5e5"/><text x="{2}" y="{3:.1}" text-anchor="end" class="tick">{v:.2}</text>"##,
            y(v),
            LEFT + PLOT_W,
            LEFT - 6.0,
            y(v) + 4.0
        );
    }
    let every = (rounds.len() / 10).max(1);
    for i in (0..=rounds.len()).step_by(every) {
        let _ = write!(
            svg,
            r#"<text x="{:.1}" y="{}" text-anchor="middle" class="tick">{i}</text>"#,
            x(i),
            TOP + PLOT_H + 14.0
        );
    }
    let _ = write!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle" class="tick">round (in commit order)</text>"#,
        LEFT + PLOT_W / 2.0,
        TOP + PLOT_H + 30.0
    );
    for (p, provider) in providers.iter().enumerate() {
        let mut points = vec![(x(0), y(initial))];
        for (i, round) in rounds.iter().enumerate() {
            if let Some(v) = round.after.get(provider) {
                points.push((x(i + 1), y(*v)));
            }
        }
        let path: Vec<String> = points
            .iter()
            .map(|(px, py)| format!("{px:.1},{py:.1}"))
            .collect();
        let _ = write!(
            svg,
            r#"<polyline fill="none" stroke="{}" stroke-width="2" points="{}"><title>{}</title></polyline>"#,
            colour(p),
            path.join(" "),
            esc(provider)
        );
        let last = rounds
            .iter()
            .rev()
            .find_map(|r| r.after.get(provider))
            .copied();
        let _ = write!(
            svg,
            r#"<rect x="{}" y="{}" width="12" height="12" fill="{}"/><text x="{}" y="{}" class="label">{} {}</text>"#,
            LEFT + PLOT_W + 14.0,
            TOP + 20.0 * p as f64,
            colour(p),
            LEFT + PLOT_W + 30.0,
            TOP + 20.0 * p as f64 + 11.0,
            esc(&short(provider, 20)),
            last.map(|v| format!("{v:.2}")).unwrap_or_default()
        );
    }
    svg + "</svg>"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heatmap_has_a_cell_per_pair_and_escapes_names() {
        let providers = vec!["a<b".to_string(), "c".to_string()];
        let matrix = vec![
            vec![Hundredths(100), Hundredths(40)],
            vec![Hundredths(40), Hundredths(100)],
        ];
        let svg = heatmap(&providers, &matrix, Some("c"));
        assert_eq!(svg.matches("<rect").count(), 4);
        assert!(svg.contains("a&lt;b") && !svg.contains("a<b"), "{svg}");
        assert!(svg.contains(">0.40<") && svg.contains(">1.00<"), "{svg}");
        assert!(svg.contains(r#"class="label winner""#));
        assert_eq!(heat(Hundredths(0)), "#f7fbff");
        assert_eq!(heat(Hundredths(100)), "#08306b");
    }

    #[test]
    fn ticks_stay_few() {
        for span in [1.0, 7.0, 45.0, 400.0, 5000.0, 1.6e7] {
            assert!(span / tick_step(span) <= 8.0, "{span}");
        }
    }
}
