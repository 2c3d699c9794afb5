//! TF-IDF cosine, the paper's lexical baseline, computed as the paper's `tfidf_similarity(a, b)`
//! does: a fresh scikit-learn `TfidfVectorizer` fitted on the two plans being compared (each step
//! a token, raw term counts, smooth idf `ln(3 / (1 + df)) + 1` with df counted in those two plans,
//! l2-normalised vectors), then their cosine. A pair's score therefore does not depend on the other
//! plans of the round, and the matrix is the trait's default. It ignores step order, which is the
//! weakness the paper shows.

use super::Similarity;
use crate::plan::Step;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Copy, Default)]
pub struct TfIdf;

/// The l2-normalised tf-idf vectors of two plans over their sorted common vocabulary.
fn vectors(a: &[Step], b: &[Step]) -> [Vec<f64>; 2] {
    let mut vocabulary: BTreeMap<&Step, usize> = BTreeMap::new();
    for step in a.iter().chain(b) {
        vocabulary.entry(step).or_insert(0);
    }
    for (i, v) in vocabulary.values_mut().enumerate() {
        *v = i;
    }
    let counts = |plan: &[Step]| {
        let mut tf = vec![0.0; vocabulary.len()];
        for step in plan {
            tf[vocabulary[step]] += 1.0;
        }
        tf
    };
    let tf = [counts(a), counts(b)];
    // scikit-learn's smooth idf for two documents: ln((1 + 2) / (1 + df)) + 1.
    let idf: Vec<f64> = (0..vocabulary.len())
        .map(|t| {
            let df = tf.iter().filter(|doc| doc[t] > 0.0).count() as f64;
            (3.0 / (1.0 + df)).ln() + 1.0
        })
        .collect();
    tf.map(|doc| {
        let weighted: Vec<f64> = doc.iter().zip(&idf).map(|(t, i)| t * i).collect();
        let n = norm(&weighted);
        weighted.iter().map(|x| x / n).collect()
    })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

impl Similarity for TfIdf {
    fn name(&self) -> &'static str {
        "tfidf"
    }

    /// Two empty plans count as identical; an empty plan shares no step with any other.
    fn similarity(&self, a: &[Step], b: &[Step]) -> f64 {
        match (a.is_empty(), b.is_empty()) {
            (true, true) => 1.0,
            (true, false) | (false, true) => 0.0,
            (false, false) => {
                let [u, v] = vectors(a, b);
                // The paper divides by the norms again although the vectors are normalised; doing
                // the same keeps the float result, and so its rounding, identical.
                (dot(&u, &v) / (norm(&u) * norm(&v))).clamp(0.0, 1.0)
            }
        }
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
