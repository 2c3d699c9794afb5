//! The provider registry (RegisterOracle: which oracle identity answers for which provider and
//! model) and the providers' reputations (the running means every verified round updates).
//!
//! Invariants: a provider is registered once per name, by the oracle org's admin, under the
//! committee's rules ([`committee::check_registration`](crate::committee::check_registration));
//! reputations are written only by [`update_reputations`], from a verified round's scores.

use super::{PROVIDER, REPUTATION};
use crate::committee;
use crate::contract::{check_id, decode, json, Args, Outcome};
use crate::identity::{require, require_member};
use crate::ledger::{composite_key, last_attribute, TxContext, WriteSet};
use crate::refuse;
use skillchain_api::identity::ORACLE_ADMIN;
use skillchain_api::oracle::{ProviderRecord, ReputationView};
use skillchain_api::report::ProviderRegistration;
use skillchain_plan::{Hundredths, Reputation};
use std::collections::BTreeMap;

pub(super) async fn load_providers(
    ledger: &dyn TxContext,
) -> Outcome<BTreeMap<String, ProviderRecord>> {
    let mut providers = BTreeMap::new();
    for (_, bytes) in ledger.get_by_partial_key(PROVIDER, &[]).await? {
        let record: ProviderRecord = decode("provider registration", &bytes)?;
        providers.insert(record.registration.provider.clone(), record);
    }
    Ok(providers)
}

pub(super) async fn load_reputations(
    ledger: &dyn TxContext,
) -> Outcome<BTreeMap<String, Reputation>> {
    let mut reputations = BTreeMap::new();
    for (key, bytes) in ledger.get_by_partial_key(REPUTATION, &[]).await? {
        reputations.insert(
            last_attribute(&key).to_string(),
            decode("reputation", &bytes)?,
        );
    }
    Ok(reputations)
}

/// Writes every provider's reputation after `round`; the views `PlanCommitted` shows.
pub(super) fn update_reputations(
    writes: &mut WriteSet,
    round: &skillchain_plan::Outcome,
    registrations: &BTreeMap<String, ProviderRegistration>,
) -> Vec<ReputationView> {
    round
        .scores
        .iter()
        .map(|score| {
            writes.put_json(
                composite_key(REPUTATION, &[&score.provider]),
                &score.reputation_after,
            );
            reputation_view(
                &score.provider,
                &registrations[&score.provider].model,
                score.reputation_after,
                round.initial_reputation,
            )
        })
        .collect()
}

fn reputation_view(
    provider: &str,
    model: &str,
    reputation: Reputation,
    initial: Hundredths,
) -> ReputationView {
    ReputationView {
        provider: provider.to_string(),
        model: model.to_string(),
        total: reputation.total,
        rounds: reputation.rounds,
        value: reputation.value(initial).as_f64(),
    }
}

pub(super) async fn get_reputations(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(&ledger.caller()?)?;
    let providers = load_providers(ledger).await?;
    let reputations = load_reputations(ledger).await?;
    let initial = Hundredths(100 * providers.len() as u64);
    let views: Vec<ReputationView> = providers
        .values()
        .map(|p| {
            let name = &p.registration.provider;
            reputation_view(
                name,
                &p.registration.model,
                reputations.get(name).copied().unwrap_or_default(),
                initial,
            )
        })
        .collect();
    json(&views)
}

pub(super) async fn register_oracle(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["oracleId", "provider", "model"])?;
    let caller = ledger.caller()?;
    require(&caller, ORACLE_ADMIN, "register an oracle")?;
    let (oracle_id, provider, model) = (
        a.text(0, "oracleId")?,
        a.text(1, "provider")?,
        a.text(2, "model")?,
    );
    check_id("the oracle id", oracle_id)?;
    check_id("the provider name", provider)?;
    if model.trim().is_empty() || model.len() > 256 || model.chars().any(char::is_control) {
        refuse!("the model {model:?} must be 1 to 256 bytes without control characters");
    }
    committee::check_registration(
        &committee::load_settings(ledger).await?,
        &load_providers(ledger).await?,
        oracle_id,
        provider,
    )?;
    let record = ProviderRecord {
        registration: ProviderRegistration {
            provider: provider.to_string(),
            model: model.to_string(),
            oracle_id: oracle_id.to_string(),
        },
        registered_by: caller.name(),
        registered_at: ledger.tx_timestamp()?,
    };
    let mut writes = WriteSet::default();
    writes.put_json(composite_key(PROVIDER, &[provider]), &record);
    writes.flush(ledger).await?;
    json(&record)
}
