//! `skillchain demo --offline`: no network; the demo's providers simulated into files, every
//! method aggregating them, and the paper's figures (`skillchain-eval`'s offline demo).

use crate::live::DEMO_PROVIDERS;
use anyhow::Result;
use skillchain_plan::{Catalog, Conditions};
use std::path::Path;

/// The offline demo over `tasks` into `out`, the providers [`DEMO_PROVIDERS`].
pub fn run(
    tasks: &Path,
    out: &Path,
    seed: u64,
    sbert_model: &Path,
    (catalog, conditions): (&Catalog, &Conditions),
) -> Result<()> {
    let providers = DEMO_PROVIDERS
        .iter()
        .map(|p| p.parse())
        .collect::<Result<Vec<_>>>()?;
    skillchain_eval::commands::offline_demo(
        tasks,
        out,
        &providers,
        seed,
        sbert_model,
        (catalog, conditions),
    )
}
