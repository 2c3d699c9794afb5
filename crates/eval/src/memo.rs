//! A memo of pairwise similarities, for measures that are expensive per pair and depend on the two
//! plans only (SBERT: the mean of step embeddings and a cosine for each pair). Most answers in a
//! sweep repeat — the ground truth, the same adversarial rewrite — so most pairs are computed once.

use skillchain_plan::{Similarity, Step};
use std::collections::HashMap;
use std::sync::{Mutex, PoisonError};

/// Two plans, the smaller first.
type Pair = (Vec<Step>, Vec<Step>);

/// `S` with every pair's similarity remembered; the matrix is the trait's default, built from
/// [`Similarity::similarity`], as for the measure itself.
pub struct Memo<S> {
    inner: S,
    pairs: Mutex<HashMap<Pair, f64>>,
}

impl<S: Similarity> Memo<S> {
    pub fn new(inner: S) -> Self {
        Memo {
            inner,
            pairs: Mutex::new(HashMap::new()),
        }
    }
}

impl<S: Similarity> Similarity for Memo<S> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    /// The measure is symmetric, so a pair is kept once, in step order.
    fn similarity(&self, a: &[Step], b: &[Step]) -> f64 {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        let key = (a.to_vec(), b.to_vec());
        if let Some(v) = self
            .pairs
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&key)
        {
            return *v;
        }
        let v = self.inner.similarity(a, b);
        self.pairs
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(key, v);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_plan::Lcs;
    use std::sync::atomic::{AtomicUsize, Ordering};

    struct Counting(AtomicUsize);

    impl Similarity for Counting {
        fn name(&self) -> &'static str {
            "counting"
        }
        fn similarity(&self, a: &[Step], b: &[Step]) -> f64 {
            self.0.fetch_add(1, Ordering::Relaxed);
            Lcs.similarity(a, b)
        }
    }

    #[test]
    fn computes_each_pair_once_in_either_order() {
        let a = [Step::new("Atlas", "Grasp"), Step::new("Vulcan", "Cut")];
        let b = [Step::new("Atlas", "Grasp")];
        let memo = Memo::new(Counting(AtomicUsize::new(0)));
        assert_eq!(memo.similarity(&a, &b), 0.5);
        assert_eq!(memo.similarity(&b, &a), 0.5);
        assert_eq!(memo.matrix(&[&a, &b, &a]), Lcs.matrix(&[&a, &b, &a]));
        // (a, b) once, then (a, a) once; the other lookups are remembered.
        assert_eq!(memo.inner.0.load(Ordering::Relaxed), 2);
        assert_eq!(memo.name(), "counting");
    }
}
