//! How long each step of a demo took, from installing the tools to the last intent's end: what
//! a newcomer waits for, printed with the closing tables and written into the summary.
//!
//! `scripts/demo.sh` takes the steps before the binary exists (tools, build) and hands their
//! times over in [`PRIOR_STEPS_VAR`]; the binary times the rest itself.

use std::fmt::Write as _;
use std::time::Duration;

/// `name=seconds` pairs separated by spaces, e.g. `tools=12 build=301`: the steps taken before
/// this process started.
pub const PRIOR_STEPS_VAR: &str = "SKILLCHAIN_DEMO_STEPS";

/// The steps in the order they were taken, each with its wall-clock time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Steps(Vec<(String, Duration)>);

impl Steps {
    /// The steps of [`PRIOR_STEPS_VAR`]'s value (none when unset), or what is wrong with it.
    pub fn prior(value: Option<&str>) -> Result<Steps, String> {
        let mut steps = Steps::default();
        for pair in value.unwrap_or_default().split_whitespace() {
            let seconds = pair
                .split_once('=')
                .and_then(|(name, s)| Some((name, s.parse::<f64>().ok()?)))
                .filter(|(name, s)| !name.is_empty() && s.is_finite() && *s >= 0.0);
            let Some((name, seconds)) = seconds else {
                return Err(format!(
                    "{PRIOR_STEPS_VAR}: {pair:?} is not NAME=SECONDS (e.g. build=301)"
                ));
            };
            steps.push(name, Duration::from_secs_f64(seconds));
        }
        Ok(steps)
    }

    pub fn push(&mut self, name: &str, took: Duration) {
        self.0.push((name.to_string(), took));
    }

    /// A Markdown table: each step's seconds and share of the whole, then the total.
    pub fn table(&self) -> String {
        let total: Duration = self.0.iter().map(|(_, d)| *d).sum();
        let mut out = String::from("| step | seconds | share |\n|---|---:|---:|\n");
        for (name, took) in &self.0 {
            let share = if total.is_zero() {
                0.0
            } else {
                100.0 * took.as_secs_f64() / total.as_secs_f64()
            };
            let _ = writeln!(out, "| {name} | {:.0} | {share:.0} % |", took.as_secs_f64());
        }
        let _ = writeln!(
            out,
            "| **total** | **{:.0}** ({}m{:02}s) | 100 % |",
            total.as_secs_f64(),
            total.as_secs() / 60,
            total.as_secs() % 60
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prior_steps_are_read_in_order_and_a_malformed_one_is_named() {
        let steps = Steps::prior(Some("tools=12 build=301.5")).unwrap();
        assert_eq!(
            steps,
            Steps(vec![
                ("tools".into(), Duration::from_secs(12)),
                ("build".into(), Duration::from_secs_f64(301.5)),
            ])
        );
        assert_eq!(Steps::prior(None).unwrap(), Steps::default());
        for bad in ["build", "build=soon", "=3", "tools=-1"] {
            let e = Steps::prior(Some(bad)).unwrap_err();
            assert!(e.contains(&format!("{bad:?} is not NAME=SECONDS")), "{e}");
        }
    }

    #[test]
    fn the_table_gives_each_share_and_the_total() {
        let mut steps = Steps::default();
        steps.push("build", Duration::from_secs(90));
        steps.push("intents", Duration::from_secs(30));
        let table = steps.table();
        assert!(table.contains("| build | 90 | 75 % |"), "{table}");
        assert!(table.contains("| intents | 30 | 25 % |"), "{table}");
        assert!(
            table.contains("| **total** | **120** (2m00s) | 100 % |"),
            "{table}"
        );
    }
}
