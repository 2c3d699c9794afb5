//! Exact match, the "majority voting" baseline: 1 if two plans are identical, else 0.

use super::Similarity;
use crate::plan::Step;

#[derive(Debug, Clone, Copy, Default)]
pub struct Exact;

impl Similarity for Exact {
    fn name(&self) -> &'static str {
        "exact"
    }

    fn similarity(&self, a: &[Step], b: &[Step]) -> f64 {
        if a == b {
            1.0
        } else {
            0.0
        }
    }
}
