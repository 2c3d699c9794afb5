//! The provider registry (RegisterOracle: which oracle identity answers for which provider and
//! model); their reputations are [`super::epochs`]'.
//!
//! Invariants: a provider is registered once per name, proposed by the oracle org's admin and
//! approved by the users' ([`super::decisions`]), under the committee's rules
//! ([`committee::check_registration`](crate::committee::check_registration)), at most
//! [`MAX_COMMITTEE_NODES`] of them.

use super::decisions::{self, Stage};
use super::PROVIDER;
use crate::committee;
use crate::contract::{check_id, decoded_all, json, Args, Outcome};
use crate::identity::require;
use crate::ledger::{composite_key, TxContext, WriteSet};
use crate::refuse;
use skillchain_api::committee::{registration_subject, MAX_COMMITTEE_NODES};
use skillchain_api::identity::{Caller, ORACLE};
use skillchain_api::oracle::{ProviderRecord, REGISTER_ORACLE};
use skillchain_api::report::ProviderRegistration;
use std::collections::BTreeMap;

pub(super) async fn load_providers(
    ledger: &dyn TxContext,
) -> Outcome<BTreeMap<String, ProviderRecord>> {
    let records: Vec<ProviderRecord> =
        decoded_all(ledger, PROVIDER, &[], "provider registration").await?;
    Ok(records
        .into_iter()
        .map(|record| (record.registration.provider.clone(), record))
        .collect())
}

/// Refuses a caller that is no registered oracle node (RegisterOracle names them).
pub(super) fn require_registered_oracle(
    caller: &Caller,
    providers: &BTreeMap<String, ProviderRecord>,
    action: &str,
) -> Outcome<()> {
    require(caller, ORACLE, action)?;
    if !providers
        .values()
        .any(|p| p.registration.oracle_id == caller.enrollment_id)
    {
        refuse!(
            "oracle identity {} is not registered (RegisterOracle names the oracle identities that may {action})",
            caller.name()
        );
    }
    Ok(())
}

/// The registered providers' registrations, by name.
pub(super) fn registrations(
    providers: &BTreeMap<String, ProviderRecord>,
) -> BTreeMap<String, ProviderRegistration> {
    providers
        .iter()
        .map(|(k, v)| (k.clone(), v.registration.clone()))
        .collect()
}

/// RegisterOracle(oracleId, provider, model): proposed by the oracle org's admin, in effect on
/// the users' admin's approval ([`decisions`]), checked at both.
pub(super) async fn register_oracle(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
    stage: Stage,
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["oracleId", "provider", "model"])?;
    let caller = ledger.caller()?;
    stage.check_caller(&caller, "register an oracle")?;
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
    let providers = load_providers(ledger).await?;
    if !providers.contains_key(provider) && providers.len() >= MAX_COMMITTEE_NODES {
        refuse!(
            "{} providers are registered, the most a committee may have ({MAX_COMMITTEE_NODES}); register {provider} in the place of one of them",
            providers.len()
        );
    }
    committee::check_registration(
        &committee::load_settings(ledger).await?,
        &providers,
        oracle_id,
        provider,
    )?;
    let (registered_by, approved_by) = match stage {
        Stage::Propose => {
            let subject = registration_subject(provider);
            return decisions::propose(ledger, subject, REGISTER_ORACLE, args, &caller).await;
        }
        Stage::Apply {
            proposed_by,
            approved_by,
        } => (proposed_by, approved_by),
    };
    let record = ProviderRecord {
        registration: ProviderRegistration {
            provider: provider.to_string(),
            model: model.to_string(),
            oracle_id: oracle_id.to_string(),
        },
        registered_by,
        registered_at: ledger.tx_timestamp()?,
        approved_by,
    };
    let mut writes = WriteSet::default();
    writes.put_json(composite_key(PROVIDER, &[provider]), &record);
    writes.flush(ledger).await?;
    json(&record)
}
