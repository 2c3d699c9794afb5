//! Fixed-point values in hundredths, the precision of the paper's similarity matrices.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A non-negative value counted in hundredths: `Hundredths(62)` is 0.62.
///
/// The paper rounds every similarity and row sum to two decimals; holding them as integers makes
/// sums and comparisons exact, so every peer derives the same winner.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
#[serde(transparent)]
pub struct Hundredths(pub u64);

impl Hundredths {
    pub const ZERO: Hundredths = Hundredths(0);
    pub const ONE: Hundredths = Hundredths(100);

    /// `num / den` rounded to hundredths, ties to even, computed exactly on integers.
    ///
    /// For ratios of plan lengths this equals Python's `round(num / den, 2)` as the paper's
    /// scripts compute it whenever `den < 40`; beyond that, Python rounds the binary double,
    /// which can differ on an exact tie such as 1/40.
    pub fn from_ratio(num: u64, den: u64) -> Hundredths {
        assert!(den > 0, "ratio with a zero denominator");
        let scaled = num as u128 * 100;
        let den = den as u128;
        let (q, r) = (scaled / den, scaled % den);
        let round_up = match (2 * r).cmp(&den) {
            std::cmp::Ordering::Greater => true,
            std::cmp::Ordering::Less => false,
            std::cmp::Ordering::Equal => q % 2 == 1,
        };
        Hundredths((q + round_up as u128) as u64)
    }

    /// A float rounded to hundredths as Python's `round(x, 2)` does: correctly rounded from the
    /// exact binary value, ties to even. Negative and non-finite inputs become zero.
    pub fn from_f64(x: f64) -> Hundredths {
        if !x.is_finite() || x <= 0.0 {
            return Hundredths::ZERO;
        }
        // Rust's fixed-precision formatting rounds the exact binary value, like Python's round.
        let text = format!("{x:.2}");
        let (int, frac) = text.split_once('.').expect("formatted with two decimals");
        let int: u64 = int.parse().expect("formatted digits");
        let frac: u64 = frac.parse().expect("formatted digits");
        Hundredths(int * 100 + frac)
    }

    pub fn as_f64(self) -> f64 {
        self.0 as f64 / 100.0
    }
}

impl std::ops::Add for Hundredths {
    type Output = Hundredths;
    fn add(self, rhs: Hundredths) -> Hundredths {
        Hundredths(self.0 + rhs.0)
    }
}

impl std::iter::Sum for Hundredths {
    fn sum<I: Iterator<Item = Hundredths>>(iter: I) -> Hundredths {
        iter.fold(Hundredths::ZERO, |a, b| a + b)
    }
}

impl fmt::Display for Hundredths {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{:02}", self.0 / 100, self.0 % 100)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_rounds_half_to_even_like_python() {
        // Python: round(1/8, 2) == 0.12, round(3/8, 2) == 0.38, round(5/8, 2) == 0.62
        assert_eq!(Hundredths::from_ratio(1, 8), Hundredths(12));
        assert_eq!(Hundredths::from_ratio(3, 8), Hundredths(38));
        assert_eq!(Hundredths::from_ratio(5, 8), Hundredths(62));
        assert_eq!(Hundredths::from_ratio(7, 8), Hundredths(88));
        assert_eq!(Hundredths::from_ratio(2, 3), Hundredths(67));
        assert_eq!(Hundredths::from_ratio(1, 3), Hundredths(33));
        assert_eq!(Hundredths::from_ratio(0, 5), Hundredths(0));
        assert_eq!(Hundredths::from_ratio(9, 9), Hundredths(100));
    }

    #[test]
    fn ratio_matches_python_round_for_short_plans() {
        // Python's round(l/m, 2) on doubles, for every ratio of plan lengths below 40 steps.
        for m in 1..40u64 {
            for l in 0..=m {
                let python_like = Hundredths::from_f64(l as f64 / m as f64);
                assert_eq!(Hundredths::from_ratio(l, m), python_like, "{l}/{m}");
            }
        }
    }

    #[test]
    fn float_rounding_is_pythons() {
        assert_eq!(Hundredths::from_f64(2.675), Hundredths(267)); // 2.67499999... in binary
        assert_eq!(Hundredths::from_f64(0.125), Hundredths(12));
        assert_eq!(Hundredths::from_f64(0.999), Hundredths(100));
        assert_eq!(Hundredths::from_f64(-0.1), Hundredths(0));
        assert_eq!(Hundredths::from_f64(f64::NAN), Hundredths(0));
    }

    #[test]
    fn displays_two_decimals() {
        assert_eq!(Hundredths(262).to_string(), "2.62");
        assert_eq!(Hundredths(5).to_string(), "0.05");
    }
}
