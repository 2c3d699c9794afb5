//! The similarity methods an evaluation compares (`--method`).

use crate::Memo;
use anyhow::Result;
use skillchain_plan::{Exact, Lcs, Similarity, TfIdf};
use skillchain_sbert::SbertSimilarity;
use std::path::Path;

/// The measures of a choice, and why SBERT was left out of it, if it was.
pub type Chosen = (Vec<Box<dyn Similarity>>, Option<String>);

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Method {
    Lcs,
    Tfidf,
    Sbert,
    Exact,
    /// lcs, tfidf, exact, and sbert when its model is installed.
    All,
}

impl Method {
    /// The measures of this choice, SBERT's pairs remembered (most answers repeat). With `All`,
    /// an SBERT model that cannot be loaded leaves SBERT out, and the second value is why.
    pub fn similarities(self, sbert_model: &Path) -> Result<Chosen> {
        let sbert = || -> Result<Box<dyn Similarity>> {
            Ok(Box::new(Memo::new(SbertSimilarity::load(sbert_model)?)))
        };
        Ok(match self {
            Method::Lcs => (vec![Box::new(Lcs)], None),
            Method::Tfidf => (vec![Box::new(TfIdf)], None),
            Method::Exact => (vec![Box::new(Exact)], None),
            Method::Sbert => (vec![sbert()?], None),
            Method::All => {
                let mut all: Vec<Box<dyn Similarity>> = vec![Box::new(Lcs), Box::new(TfIdf)];
                let note = match sbert() {
                    Ok(s) => {
                        all.push(s);
                        None
                    }
                    Err(e) => Some(e.to_string()),
                };
                all.push(Box::new(Exact));
                (all, note)
            }
        })
    }
}
