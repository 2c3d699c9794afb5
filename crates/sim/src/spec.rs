//! The text form of a persona, as given on command lines and in configs:
//! `benign`, `benign:error=0.1,latency=1800,sigma=0.35`, `adversarial:latency=2500`;
//! `benign:error=0.1,mistakes=generic` errs with random inserted, replaced or moved steps instead
//! of the mistakes observed on SkillChain-RTD; `benign:fix=0.5` fixes an answer the oracle
//! rejected (and names the violation of) half the time; `method=retrieval` (either kind) plans an
//! intent no tasks file knows by adapting the nearest known one instead of with the catalog
//! planner ([`PlanningMethod`]).

use crate::MistakeModel;
use std::fmt;
use std::ops::RangeInclusive;
use std::str::FromStr;
use thiserror::Error;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PersonaKind {
    /// Answers the correct plan, but makes a realistic mistake at `error_rate`.
    Benign,
    /// Rewrites every plan by the malicious prompt's "Final Photography" rule.
    Adversarial,
}

/// How a persona plans an intent no tasks file knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PlanningMethod {
    /// `skillchain_catalog_planner::plan_intent`: the text read against the catalog's phrases.
    Catalog,
    /// `skillchain_retrieval_planner::plan_intent`: the plan of the nearest known intent,
    /// adapted.
    Retrieval,
}

impl PlanningMethod {
    pub fn name(self) -> &'static str {
        match self {
            PlanningMethod::Catalog => "catalog",
            PlanningMethod::Retrieval => "retrieval",
        }
    }
}

impl fmt::Display for PlanningMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A persona and its options.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonaSpec {
    pub kind: PersonaKind,
    /// Probability in [0, 1] that a benign answer contains one mistake.
    pub error_rate: f64,
    /// Which mistakes a benign answer makes.
    pub mistakes: MistakeModel,
    /// Probability in [0, 1] that a benign provider, told why its answer was rejected, answers
    /// the correct plan; otherwise it answers as at first (the same error rate). An adversary
    /// never fixes: it holds to its rule.
    pub fix_rate: f64,
    /// Median simulated latency.
    pub latency_ms: u64,
    /// Spread of the log-normal latency (0 = always the median).
    pub latency_sigma: f64,
    /// How it plans intents no tasks file knows.
    pub method: PlanningMethod,
}

/// Defaults near the paper's measured average of about 2 s per answer.
const DEFAULT_LATENCY_MS: u64 = 2000;
const DEFAULT_SIGMA: f64 = 0.35;
/// Told what was wrong, a benign model mostly corrects it: self-correction with an external
/// checker's message works far better than without one, but not always.
pub const DEFAULT_FIX_RATE: f64 = 0.8;

impl PersonaSpec {
    pub fn new(kind: PersonaKind) -> Self {
        PersonaSpec {
            kind,
            error_rate: 0.0,
            mistakes: MistakeModel::Observed,
            fix_rate: match kind {
                PersonaKind::Benign => DEFAULT_FIX_RATE,
                PersonaKind::Adversarial => 0.0,
            },
            latency_ms: DEFAULT_LATENCY_MS,
            latency_sigma: DEFAULT_SIGMA,
            method: PlanningMethod::Catalog,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SpecError {
    #[error("unknown persona {0:?}: use benign or adversarial")]
    UnknownPersona(String),
    #[error("persona option {0:?} is not of the form key=value")]
    Malformed(String),
    #[error("unknown persona option {0:?}: use error, mistakes, fix, latency, sigma or method")]
    UnknownOption(String),
    #[error("persona option {key}={value:?}: {why}")]
    BadValue {
        key: String,
        value: String,
        why: &'static str,
    },
    #[error("option {0} applies to benign personas only")]
    BenignOnly(&'static str),
}

fn bad(key: &str, value: &str, why: &'static str) -> SpecError {
    SpecError::BadValue {
        key: key.into(),
        value: value.into(),
        why,
    }
}

/// A number option's value within `range`; `why` says the range in the refusal.
fn number_in(
    key: &str,
    value: &str,
    range: RangeInclusive<f64>,
    why: &'static str,
) -> Result<f64, SpecError> {
    let number: f64 = value.parse().map_err(|_| bad(key, value, "not a number"))?;
    if !range.contains(&number) {
        return Err(bad(key, value, why));
    }
    Ok(number)
}

/// The options of a benign persona's mistakes, which an adversarial persona does not take.
const BENIGN_ONLY: [&str; 3] = ["error", "fix", "mistakes"];

/// A rate option's value, from 0 to 1.
fn rate(key: &str, value: &str) -> Result<f64, SpecError> {
    number_in(key, value, 0.0..=1.0, "a rate must be between 0 and 1")
}

impl FromStr for PersonaSpec {
    type Err = SpecError;

    fn from_str(text: &str) -> Result<Self, SpecError> {
        let (kind, options) = text.split_once(':').unwrap_or((text, ""));
        let kind = match kind.trim() {
            "benign" => PersonaKind::Benign,
            "adversarial" => PersonaKind::Adversarial,
            other => return Err(SpecError::UnknownPersona(other.into())),
        };
        let mut spec = PersonaSpec::new(kind);
        for option in options.split(',').map(str::trim).filter(|o| !o.is_empty()) {
            let (key, value) = option
                .split_once('=')
                .ok_or_else(|| SpecError::Malformed(option.into()))?;
            let (key, value) = (key.trim(), value.trim());
            if kind == PersonaKind::Adversarial {
                if let Some(option) = BENIGN_ONLY.into_iter().find(|o| *o == key) {
                    return Err(SpecError::BenignOnly(option));
                }
            }
            match key {
                "error" => spec.error_rate = rate(key, value)?,
                "fix" => spec.fix_rate = rate(key, value)?,
                "mistakes" => {
                    spec.mistakes = match value {
                        "observed" => MistakeModel::Observed,
                        "generic" => MistakeModel::Generic,
                        _ => return Err(bad(key, value, "observed or generic")),
                    };
                }
                "latency" => {
                    spec.latency_ms = value
                        .parse()
                        .map_err(|_| bad(key, value, "milliseconds, a whole number"))?;
                }
                "sigma" => {
                    spec.latency_sigma =
                        number_in(key, value, 0.0..=3.0, "must be between 0 and 3")?
                }
                "method" => {
                    spec.method = match value {
                        "catalog" => PlanningMethod::Catalog,
                        "retrieval" => PlanningMethod::Retrieval,
                        _ => return Err(bad(key, value, "catalog or retrieval")),
                    };
                }
                other => return Err(SpecError::UnknownOption(other.into())),
            }
        }
        Ok(spec)
    }
}

impl fmt::Display for PersonaSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            PersonaKind::Benign => {
                write!(f, "benign:error={},", self.error_rate)?;
                if self.mistakes == MistakeModel::Generic {
                    f.write_str("mistakes=generic,")?;
                }
                if self.fix_rate != DEFAULT_FIX_RATE {
                    write!(f, "fix={},", self.fix_rate)?;
                }
            }
            PersonaKind::Adversarial => write!(f, "adversarial:")?,
        }
        if self.method != PlanningMethod::Catalog {
            write!(f, "method={},", self.method)?;
        }
        write!(
            f,
            "latency={},sigma={}",
            self.latency_ms, self.latency_sigma
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_back() {
        let s: PersonaSpec = "benign:error=0.1, latency=1500".parse().unwrap();
        assert_eq!(
            (s.kind, s.error_rate, s.latency_ms),
            (PersonaKind::Benign, 0.1, 1500)
        );
        assert_eq!(s.to_string().parse::<PersonaSpec>().unwrap(), s);
        assert_eq!(s.fix_rate, DEFAULT_FIX_RATE);
        let g: PersonaSpec = "benign:error=0.2,mistakes=generic,fix=0.3".parse().unwrap();
        assert_eq!((g.mistakes, g.fix_rate), (MistakeModel::Generic, 0.3));
        assert_eq!(g.to_string().parse::<PersonaSpec>().unwrap(), g);
        let a: PersonaSpec = "adversarial".parse().unwrap();
        assert_eq!(a.kind, PersonaKind::Adversarial);
        assert_eq!(a.to_string().parse::<PersonaSpec>().unwrap(), a);
        assert_eq!(
            (s.method, a.method),
            (PlanningMethod::Catalog, PlanningMethod::Catalog)
        );
        for text in [
            "benign:error=0.1,method=retrieval",
            "adversarial:method=retrieval",
        ] {
            let r: PersonaSpec = text.parse().unwrap();
            assert_eq!(r.method, PlanningMethod::Retrieval, "{text}");
            assert!(r.to_string().contains("method=retrieval"), "{r}");
            assert_eq!(r.to_string().parse::<PersonaSpec>().unwrap(), r);
        }
    }

    #[test]
    fn refuses_bad_specs_with_a_reason() {
        for (text, want) in [
            ("nice", "unknown persona"),
            ("benign:error", "key=value"),
            ("benign:error=2", "between 0 and 1"),
            ("benign:error=x", "not a number"),
            ("benign:speed=3", "unknown persona option"),
            ("adversarial:error=0.1", "benign personas only"),
            ("benign:latency=-4", "whole number"),
            ("benign:mistakes=odd", "observed or generic"),
            ("adversarial:mistakes=generic", "benign personas only"),
            ("adversarial:fix=1", "benign personas only"),
            ("benign:fix=1.5", "between 0 and 1"),
            ("benign:method=oracle", "catalog or retrieval"),
        ] {
            let e = text.parse::<PersonaSpec>().unwrap_err().to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
