//! Longest Common Subsequence similarity, the paper's order-aware measure:
//! `|LCS(a, b)| / max(|a|, |b|)`, 1 when both plans are empty.
//!
//! Two exact algorithms compute the LCS length: the classic dynamic programme and Hyyrö's
//! bit-parallel one (64 cells of the DP per machine word). The benchmark in `benches/` measured the
//! bit-parallel version faster at every size tried (see the crate README), so [`lcs_length`] uses
//! it; the DP stays as the reference the property tests check it against.

use super::{symmetric_matrix, Similarity, SimilarityMatrix};
use crate::fixed::Hundredths;
use crate::plan::Step;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Copy, Default)]
pub struct Lcs;

/// Length of the LCS of two symbol sequences, by dynamic programming in O(|a|·|b|) time and
/// O(|b|) memory.
pub fn lcs_length_dp<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    let mut row = vec![0usize; b.len() + 1];
    for x in a {
        let mut diagonal = 0;
        for (j, y) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = if x == y {
                diagonal + 1
            } else {
                above.max(row[j])
            };
            diagonal = above;
        }
    }
    row[b.len()]
}

/// Length of the LCS of two sequences of small symbol ids (each `< alphabet`), by Hyyrö's
/// bit-parallel algorithm in O(|a|·|b|/64) word operations.
pub fn lcs_length_bit_parallel(a: &[u32], b: &[u32], alphabet: usize) -> usize {
    if a.is_empty() || b.is_empty() {
        return 0;
    }
    let words = a.len().div_ceil(64);
    // match_masks[c * words + w]: bit i set where a[64 w + i] == c.
    let mut match_masks = vec![0u64; alphabet * words];
    for (i, &c) in a.iter().enumerate() {
        match_masks[c as usize * words + i / 64] |= 1 << (i % 64);
    }
    let mut v = vec![u64::MAX; words];
    for &c in b {
        let m = &match_masks[c as usize * words..(c as usize + 1) * words];
        let mut carry = false;
        for w in 0..words {
            let u = v[w] & m[w];
            let (sum, c1) = v[w].overflowing_add(u);
            let (sum, c2) = sum.overflowing_add(carry as u64);
            carry = c1 || c2;
            v[w] = sum | (v[w] & !m[w]);
        }
    }
    let tail_bits = a.len() % 64;
    let zeros: usize = v
        .iter()
        .enumerate()
        .map(|(w, &x)| {
            let x = if w == words - 1 && tail_bits != 0 {
                x | (u64::MAX << tail_bits)
            } else {
                x
            };
            x.count_zeros() as usize
        })
        .sum();
    zeros
}

/// Gives every distinct step of a round a small id, in sorted order, so the ids do not depend on
/// which provider answered first.
fn intern(plans: &[&[Step]]) -> (Vec<Vec<u32>>, usize) {
    let mut ids: BTreeMap<&Step, u32> = BTreeMap::new();
    for plan in plans {
        for step in plan.iter() {
            ids.entry(step).or_insert(0);
        }
    }
    for (i, id) in ids.values_mut().enumerate() {
        *id = i as u32;
    }
    let seqs = plans
        .iter()
        .map(|p| p.iter().map(|s| ids[s]).collect())
        .collect();
    (seqs, ids.len())
}

/// LCS length of two plans.
pub fn lcs_length(a: &[Step], b: &[Step]) -> usize {
    let (seqs, alphabet) = intern(&[a, b]);
    lcs_length_bit_parallel(&seqs[0], &seqs[1], alphabet)
}

/// `|LCS| / max` as an exact integer ratio, rounded to hundredths ties-to-even.
fn rounded(lcs: usize, a: usize, b: usize) -> Hundredths {
    match a.max(b) {
        0 => Hundredths::ONE,
        longest => Hundredths::from_ratio(lcs as u64, longest as u64),
    }
}

impl Similarity for Lcs {
    fn name(&self) -> &'static str {
        "lcs"
    }

    fn similarity(&self, a: &[Step], b: &[Step]) -> f64 {
        match a.len().max(b.len()) {
            0 => 1.0,
            longest => lcs_length(a, b) as f64 / longest as f64,
        }
    }

    /// Integer-exact: no float is involved between the plans and the rounded entries.
    fn matrix(&self, plans: &[&[Step]]) -> SimilarityMatrix {
        let (seqs, alphabet) = intern(plans);
        symmetric_matrix(plans.len(), |i, j| {
            let l = lcs_length_bit_parallel(&seqs[i], &seqs[j], alphabet);
            rounded(l, seqs[i].len(), seqs[j].len())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dp_known_values() {
        assert_eq!(lcs_length_dp(b"ABCBDAB", b"BDCABA"), 4);
        assert_eq!(lcs_length_dp(b"", b"ABC"), 0);
        assert_eq!(lcs_length_dp(b"AAA", b"AA"), 2);
    }

    #[test]
    fn bit_parallel_agrees_across_word_boundaries() {
        // Lengths around 64 and 128 exercise the carry between words.
        for n in [1usize, 63, 64, 65, 127, 128, 129, 200] {
            let a: Vec<u32> = (0..n).map(|i| ((i * 7 + i / 3) % 5) as u32).collect();
            let b: Vec<u32> = (0..n + 3).map(|i| ((i * 3 + i / 5) % 5) as u32).collect();
            assert_eq!(
                lcs_length_bit_parallel(&a, &b, 5),
                lcs_length_dp(&a, &b),
                "n={n}"
            );
            assert_eq!(
                lcs_length_bit_parallel(&b, &a, 5),
                lcs_length_dp(&b, &a),
                "n={n}"
            );
        }
    }

    #[test]
    fn similarity_is_lcs_over_the_longer_plan() {
        let s = |t: &str| -> Vec<Step> {
            t.split(';')
                .map(|x| {
                    let (r, k) = x.split_once(':').unwrap();
                    Step::new(r, k)
                })
                .collect()
        };
        let a = s("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit");
        let b = s("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit");
        assert_eq!(Lcs.similarity(&a, &b), 0.5);
        assert_eq!(Lcs.similarity(&[], &[]), 1.0);
        assert_eq!(Lcs.similarity(&a, &[]), 0.0);
        let m = Lcs.matrix(&[&a, &b, &[]]);
        assert_eq!(m[0], [Hundredths(100), Hundredths(50), Hundredths(0)]);
        assert_eq!(m[2][2], Hundredths(100));
    }
}
