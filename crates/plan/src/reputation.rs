//! Provider reputation: the running mean of every consensus score (row sum) a provider received,
//! kept as an exact rational so that every peer compares weighted scores identically.

use crate::fixed::Hundredths;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// A provider's reputation: `total / rounds` hundredths, or the initial value before any round.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Reputation {
    /// Sum of every row sum received, in hundredths.
    pub total: Hundredths,
    /// How many rounds the mean is built on.
    pub rounds: u64,
}

/// An exact non-negative rational in hundredths, `num / den`.
#[derive(Debug, Clone, Copy)]
pub struct Ratio {
    pub num: u128,
    pub den: u128,
}

impl Ratio {
    pub fn as_f64(self) -> f64 {
        self.num as f64 / self.den as f64 / 100.0
    }

    /// Multiplies by a value in hundredths; the result is in hundredths squared, which is fine for
    /// comparing products of the same kind.
    pub fn times(self, h: Hundredths) -> Ratio {
        Ratio {
            num: self.num * h.0 as u128,
            den: self.den,
        }
    }
}

impl PartialEq for Ratio {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Ratio {}
impl PartialOrd for Ratio {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Ratio {
    fn cmp(&self, other: &Self) -> Ordering {
        (self.num * other.den).cmp(&(other.num * self.den))
    }
}

impl Reputation {
    /// The reputation's value; `initial` (the paper: N, the number of providers) before any round.
    pub fn value(&self, initial: Hundredths) -> Ratio {
        match self.rounds {
            0 => Ratio {
                num: initial.0 as u128,
                den: 1,
            },
            n => Ratio {
                num: self.total.0 as u128,
                den: n as u128,
            },
        }
    }

    /// The reputation after one more round in which the provider received `score`.
    pub fn record(self, score: Hundredths) -> Reputation {
        Reputation {
            total: self.total + score,
            rounds: self.rounds + 1,
        }
    }
}

/// The paper's float reputation, `sum(scores) / len(scores)` summed left to right in doubles as
/// Python does, for reproducing its `reputations.csv` digit for digit. Never used to select.
pub fn paper_float_mean(scores: &[Hundredths], initial: Hundredths) -> f64 {
    if scores.is_empty() {
        return initial.as_f64();
    }
    scores.iter().fold(0.0, |acc, s| acc + s.as_f64()) / scores.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_initial_then_is_the_running_mean() {
        let four = Hundredths(400);
        let r = Reputation::default();
        assert_eq!(r.value(four).as_f64(), 4.0);
        let r = r.record(Hundredths(250)).record(Hundredths(300));
        assert_eq!(r.value(four).as_f64(), 2.75);
        assert_eq!(
            r,
            Reputation {
                total: Hundredths(550),
                rounds: 2
            }
        );
    }

    #[test]
    fn ratios_compare_exactly() {
        let a = Ratio { num: 1, den: 3 };
        let b = Ratio { num: 2, den: 6 };
        assert_eq!(a, b);
        assert!(
            Ratio {
                num: 333_333,
                den: 1_000_000
            } < a
        );
    }

    #[test]
    fn float_mean_is_pythons() {
        let s = [Hundredths(312), Hundredths(262), Hundredths(400)];
        assert_eq!(
            paper_float_mean(&s, Hundredths(400)),
            (0.0 + 3.12 + 2.62 + 4.0) / 3.0
        );
        assert_eq!(paper_float_mean(&[], Hundredths(400)), 4.0);
    }
}
