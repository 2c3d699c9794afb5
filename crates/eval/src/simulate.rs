//! Model-output files (`skillchain simulate`) in the paper's format from simulated personas.

use crate::data::{csv_text, Files};
use anyhow::{bail, Context, Result};
use skillchain_plan::{Catalog, Plan};
use skillchain_rtd::Task;
use skillchain_sim::{FleetRoles, PersonaSpec, SimulatedProvider};
use std::path::PathBuf;

/// `NAME=PERSONA[:options]` from the command line.
#[derive(Debug, Clone)]
pub struct ProviderArg {
    pub name: String,
    pub spec: PersonaSpec,
}

impl std::str::FromStr for ProviderArg {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> Result<Self> {
        let (name, spec) = text.split_once('=').with_context(|| {
            format!("provider {text:?} is not of the form NAME=PERSONA[:options]")
        })?;
        let name = name.trim();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
        {
            bail!("provider name {name:?} must be letters, digits, '.', '_' or '-' (it becomes a file name)");
        }
        let spec = spec
            .parse()
            .map_err(|e| anyhow::anyhow!("provider {name}: {e}"))?;
        Ok(ProviderArg {
            name: name.to_string(),
            spec,
        })
    }
}

/// One `llm_<name>.csv` per provider; a `Simulated` column says how each answer was made.
pub fn simulate(
    tasks: &[Task],
    truths: &[Plan],
    providers: &[ProviderArg],
    seed: u64,
    catalog: &Catalog,
) -> Result<Files> {
    let mut files = Files::new();
    for (i, p) in providers.iter().enumerate() {
        if providers[..i].iter().any(|q| q.name == p.name) {
            bail!("provider {} is given twice", p.name);
        }
        let mut sim = SimulatedProvider::new(
            p.spec.clone(),
            &p.name,
            seed,
            catalog.clone(),
            FleetRoles::skillchain_rtd(),
        );
        let rows: Vec<Vec<String>> = tasks
            .iter()
            .zip(truths)
            .map(|(task, truth)| {
                let a = sim.answer(truth);
                let how = match a.mistake {
                    Some(m) => format!("simulated {} seed={seed} mistake={m:?}", p.spec),
                    None => format!("simulated {} seed={seed}", p.spec),
                };
                vec![
                    task.id.clone(),
                    task.intent.clone(),
                    a.text,
                    a.latency_ms.to_string(),
                    how,
                ]
            })
            .collect();
        let header = ["ID", "Task", "Decomposition", "Latency", "Simulated"].map(String::from);
        files.push((
            PathBuf::from(format!("llm_{}.csv", p.name)),
            csv_text(&header, &rows, b','),
        ));
    }
    Ok(files)
}
