//! SBERT left out of this build (no `model` feature): [`SbertSimilarity::load`] always refuses
//! with [`SbertError::NotBuilt`], so no value of the type exists and nothing else is reachable.

use crate::SbertError;
use skillchain_plan::{Similarity, Step};
use std::convert::Infallible;
use std::path::Path;

/// Stands in for the model in a build without it; never constructed.
pub struct SbertSimilarity(Infallible);

impl SbertSimilarity {
    /// Refuses: this build has no model to load.
    pub fn load(_dir: &Path) -> Result<Self, SbertError> {
        Err(SbertError::NotBuilt)
    }
}

impl Similarity for SbertSimilarity {
    fn name(&self) -> &'static str {
        "sbert"
    }

    fn similarity(&self, _a: &[Step], _b: &[Step]) -> f64 {
        match self.0 {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loading_says_how_to_build_the_model_in() {
        let message = SbertSimilarity::load(Path::new("anywhere"))
            .err()
            .unwrap()
            .to_string();
        assert!(message.contains("--features sbert"), "{message}");
    }
}
