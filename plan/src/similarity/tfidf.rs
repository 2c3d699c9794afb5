//! TF-IDF cosine, the paper's lexical baseline, with scikit-learn's conventions: each step is a
//! token, raw term counts, smooth idf `ln((1 + n) / (1 + df)) + 1`, l2-normalised vectors.
//! Document frequencies come from the plans being compared (the round, or a plan and its ground
//! truth). It ignores step order, which is the weakness the paper shows.

use super::{symmetric_matrix, Similarity, SimilarityMatrix};
use crate::fixed::Hundredths;
use crate::plan::Step;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Copy, Default)]
pub struct TfIdf;

/// l2-normalised tf-idf vectors over a sorted vocabulary, one per plan.
fn vectors(plans: &[&[Step]]) -> Vec<Vec<f64>> {
    let mut vocabulary: BTreeMap<&Step, usize> = BTreeMap::new();
    for plan in plans {
        for step in plan.iter() {
            vocabulary.entry(step).or_insert(0);
        }
    }
    for (i, v) in vocabulary.values_mut().enumerate() {
        *v = i;
    }
    let mut df = vec![0usize; vocabulary.len()];
    let counts: Vec<Vec<f64>> = plans
        .iter()
        .map(|plan| {
            let mut tf = vec![0.0; vocabulary.len()];
            for step in plan.iter() {
                tf[vocabulary[step]] += 1.0;
            }
            for (t, c) in tf.iter().enumerate() {
                if *c > 0.0 {
                    df[t] += 1;
                }
            }
            tf
        })
        .collect();
    let n = plans.len() as f64;
    let idf: Vec<f64> = df
        .iter()
        .map(|&d| ((1.0 + n) / (1.0 + d as f64)).ln() + 1.0)
        .collect();
    counts
        .into_iter()
        .map(|tf| {
            let mut v: Vec<f64> = tf.iter().zip(&idf).map(|(t, i)| t * i).collect();
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 0.0 {
                v.iter_mut().for_each(|x| *x /= norm);
            }
            v
        })
        .collect()
}

fn cosine(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Cosine of two vectors of the same fit; two empty plans count as identical.
fn entry(plans: &[&[Step]], vecs: &[Vec<f64>], i: usize, j: usize) -> f64 {
    if plans[i].is_empty() && plans[j].is_empty() {
        1.0
    } else {
        cosine(&vecs[i], &vecs[j]).clamp(0.0, 1.0)
    }
}

impl Similarity for TfIdf {
    fn name(&self) -> &'static str {
        "tfidf"
    }

    fn similarity(&self, a: &[Step], b: &[Step]) -> f64 {
        let plans = [a, b];
        entry(&plans, &vectors(&plans), 0, 1)
    }

    fn matrix(&self, plans: &[&[Step]]) -> SimilarityMatrix {
        let vecs = vectors(plans);
        symmetric_matrix(plans.len(), |i, j| {
            Hundredths::from_f64(entry(plans, &vecs, i, j))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steps(s: &str) -> Vec<Step> {
        s.split(';')
            .map(|t| {
                let (r, k) = t.split_once(':').unwrap();
                Step::new(r, k)
            })
            .collect()
    }

    #[test]
    fn ignores_order() {
        let a = steps("Atlas:Grasp;Vulcan:Cut;Iris:Measure");
        let b = steps("Iris:Measure;Atlas:Grasp;Vulcan:Cut");
        assert!((TfIdf.similarity(&a, &b) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn matches_scikit_learn_on_a_known_case() {
        // By hand, as scikit-learn's TfidfVectorizer computes it: with n = 2 documents the shared
        // term has idf ln(3/3) + 1 = 1 and each unique term ln(3/2) + 1; a = (2, idf, 0),
        // b = (1, 0, idf) over (Grasp, Cut, Measure).
        let a = steps("Atlas:Grasp;Atlas:Grasp;Vulcan:Cut");
        let b = steps("Atlas:Grasp;Iris:Measure");
        let idf = 1.0 + (1.5f64).ln();
        let expected = 2.0 / ((4.0 + idf * idf).sqrt() * (1.0 + idf * idf).sqrt());
        assert!((TfIdf.similarity(&a, &b) - expected).abs() < 1e-12);
    }

    #[test]
    fn empty_plans() {
        let a = steps("Atlas:Grasp");
        assert_eq!(TfIdf.similarity(&a, &[]), 0.0);
        assert_eq!(TfIdf.similarity(&[], &[]), 1.0);
    }
}
