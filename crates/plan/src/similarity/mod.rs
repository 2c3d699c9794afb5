//! Plan similarity measures behind one trait: the paper's LCS, and its baselines TF-IDF and
//! exact match. Other measures (SBERT) implement the same trait in their own crates.

mod exact;
pub mod lcs;
mod tfidf;

pub use exact::Exact;
pub use lcs::Lcs;
pub use tfidf::TfIdf;

use crate::fixed::Hundredths;
use crate::plan::Step;

/// A square matrix of rounded similarities, row `i` column `j` = sim(plan i, plan j).
pub type SimilarityMatrix = Vec<Vec<Hundredths>>;

/// A similarity between plans, in [0, 1], symmetric, 1 for equal plans (also for two empty ones).
///
/// An empty slice stands for an invalid or missing answer, which the paper scores as an empty plan.
pub trait Similarity: Send + Sync {
    /// Short name used in file names and reports (`lcs`, `tfidf`, `exact`, `sbert`).
    fn name(&self) -> &'static str;

    /// The unrounded similarity of two plans.
    fn similarity(&self, a: &[Step], b: &[Step]) -> f64;

    /// The pairwise matrix of a round: 1 on the diagonal, every other entry rounded to hundredths.
    /// Each entry depends on its two plans only, as in the paper's scripts; a measure overrides
    /// this only to compute the same entries faster or more exactly (LCS, on integers).
    fn matrix(&self, plans: &[&[Step]]) -> SimilarityMatrix {
        symmetric_matrix(plans.len(), |i, j| {
            Hundredths::from_f64(self.similarity(plans[i], plans[j]))
        })
    }
}

/// Builds a matrix with 1 on the diagonal from the upper triangle, so each pair is computed once.
pub(crate) fn symmetric_matrix(
    n: usize,
    mut entry: impl FnMut(usize, usize) -> Hundredths,
) -> SimilarityMatrix {
    let mut m = vec![vec![Hundredths::ONE; n]; n];
    let pairs = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j)));
    for (i, j) in pairs {
        let v = entry(i, j);
        m[i][j] = v;
        m[j][i] = v;
    }
    m
}
