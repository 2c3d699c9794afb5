//! TF-IDF cosine between term sets, in integers: binary term frequency, smooth inverse document
//! frequency `log2((n + 1) / (df + 1)) + 1` in 1/256ths (an integer logarithm, so that every
//! machine computes the same weights), skills weighed more, and cosines compared through their
//! squares as exact ratios of `u128`s.
//!
//! Bounds: a weight is at most 3 · 256 · 65 < 2^16 (n ≤ u64::MAX) and a text has at most
//! [`crate::MAX_WORDS`] < 2^8 terms, so a dot product or squared norm is below 2^40 and every
//! product formed here below 2^121.

use skillchain_plan::Hundredths;
use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet};

/// How a term that is a work skill begins (`@Vulcan:Cut`); no word can, words being letters and
/// digits.
pub(crate) const SKILL_TERM: char = '@';
/// How many times a skill weighs what a word of the same idf does: what the text asks to be done
/// matters more than what it is done to (measured on `benchmarks/intents/tuning.csv`).
const SKILL_WEIGHT: u128 = 3;
/// Fractional bits of the logarithm.
const FRACTION_BITS: u32 = 8;
const ONE: u128 = 1 << FRACTION_BITS;

/// `log2(m)` in 1/256ths, rounded down, for `m ≥ 1`: the integer part from the highest bit, each
/// fractional bit from squaring the mantissa (kept with 32 fractional bits).
fn log2_fixed(m: u64) -> u128 {
    let m = m.max(1);
    let int = m.ilog2();
    // The mantissa m / 2^int in [1, 2), as a 32-bit fraction (low bits of a large m are dropped).
    let mut x: u128 = (u128::from(m) << 32) >> int;
    let mut fraction = 0u128;
    for _ in 0..FRACTION_BITS {
        x = (x * x) >> 32;
        fraction <<= 1;
        if x >= 2 << 32 {
            fraction |= 1;
            x >>= 1;
        }
    }
    (u128::from(int) << FRACTION_BITS) | fraction
}

/// How alike a query and a document are: the cosine as its square, `dot² / (|q|² |d|²)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cosine {
    dot: u128,
    query: u128,
    document: u128,
}

impl Cosine {
    /// The cosine in hundredths, rounded down (0 when either text has no terms).
    pub fn hundredths(self) -> Hundredths {
        let norms = self.query * self.document;
        if norms == 0 {
            return Hundredths(0);
        }
        let squared = self.dot * self.dot * 10_000 / norms;
        Hundredths(squared.isqrt() as u64)
    }

    /// Whether the cosine is at least `h` hundredths, exactly; a text without terms is like
    /// nothing.
    pub fn at_least(self, h: Hundredths) -> bool {
        let (h, norms) = (u128::from(h.0), self.query * self.document);
        norms > 0 && self.dot * self.dot * 10_000 >= h * h * norms
    }

    /// This cosine beside `other` (of the same query), exactly.
    fn cmp(self, other: Cosine) -> Ordering {
        (self.dot * self.dot * other.document).cmp(&(other.dot * other.dot * self.document))
    }
}

/// The documents' terms and how many documents hold each term.
pub(crate) struct Index {
    documents: Vec<BTreeSet<String>>,
    frequency: BTreeMap<String, u64>,
}

impl Index {
    pub fn new(documents: Vec<BTreeSet<String>>) -> Index {
        let mut frequency: BTreeMap<String, u64> = BTreeMap::new();
        for term in documents.iter().flatten() {
            *frequency.entry(term.clone()).or_default() += 1;
        }
        Index {
            documents,
            frequency,
        }
    }

    /// A term's weight: its idf, a word no document holds weighed as one a single document
    /// holds (rare, so it tells against every document alike), a skill ([`SKILL_TERM`])
    /// [`SKILL_WEIGHT`] times.
    fn weight(&self, term: &str) -> u128 {
        let n = self.documents.len() as u64;
        let df = self.frequency.get(term).copied().unwrap_or(0).max(1).min(n);
        let idf =
            log2_fixed(n.saturating_add(1)).saturating_sub(log2_fixed(df.saturating_add(1))) + ONE;
        if term.starts_with(SKILL_TERM) {
            SKILL_WEIGHT * idf
        } else {
            idf
        }
    }

    fn norm(&self, terms: &BTreeSet<String>) -> u128 {
        terms.iter().map(|t| self.weight(t).pow(2)).sum()
    }

    /// Every document with how alike it is to `query`, the most alike first; among equals the
    /// first in order.
    pub fn ranked(&self, query: &BTreeSet<String>) -> Vec<(usize, Cosine)> {
        let query_norm = self.norm(query);
        let mut ranked: Vec<(usize, Cosine)> = self
            .documents
            .iter()
            .enumerate()
            .map(|(i, document)| {
                let cosine = Cosine {
                    dot: query
                        .intersection(document)
                        .map(|t| self.weight(t).pow(2))
                        .sum(),
                    query: query_norm,
                    // A document without terms is like one whose terms no query has (its dot
                    // product is 0): a norm of 0 would make it equal to every other.
                    document: self.norm(document).max(1),
                };
                (i, cosine)
            })
            .collect();
        // Stable: equals keep the documents' order.
        ranked.sort_by(|(_, a), (_, b)| b.cmp(*a));
        ranked
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_integer_logarithm_is_the_logarithm_rounded_down() {
        for m in [1u64, 2, 3, 5, 10, 31, 64, 1000, 123_456_789, u64::MAX] {
            let want = ((m as f64).log2() * 256.0).floor() as u128;
            let got = log2_fixed(m);
            assert!(got.abs_diff(want) <= 1, "log2({m}): {got} vs {want}");
        }
        assert_eq!(log2_fixed(1), 0);
        assert_eq!(log2_fixed(2), 256);
        assert_eq!(log2_fixed(1024), 2560);
    }

    fn set(words: &str) -> BTreeSet<String> {
        words.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn rare_shared_terms_weigh_more_than_common_ones() {
        let index = Index::new(vec![
            set("paint box red"),
            set("paint chair blue"),
            set("paint lid"),
            set("cut rod"),
        ]);
        let ranked = index.ranked(&set("paint chair"));
        let (nearest, cosine) = ranked[0];
        assert_eq!(nearest, 1);
        assert_eq!(
            ranked.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
            [1, 2, 0, 3]
        );
        assert!(cosine.at_least(Hundredths(70)), "{:?}", cosine.hundredths());
        assert!(!cosine.at_least(Hundredths(100)));
        let unlike = index.ranked(&set("weather"));
        assert_eq!(
            unlike.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
            [0, 1, 2, 3]
        );
        assert_eq!(unlike[0].1.hundredths(), Hundredths(0));
        let (_, same) = index.ranked(&set("cut rod"))[0];
        assert_eq!(same.hundredths(), Hundredths(100));
        assert!(same.at_least(Hundredths(100)));
        assert!(Index::new(Vec::new()).ranked(&set("cut")).is_empty());
    }
}
