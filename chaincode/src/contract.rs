//! What both contracts share: the dispatch interface, argument decoding, refusals, pagination.

use crate::ledger::{call_args, last_attribute, StateError, TxContext, WriteSet};
use async_trait::async_trait;
use serde::de::DeserializeOwned;
use serde::Serialize;
use skillchain_api::json::{json_depth, MAX_JSON_DEPTH};
use skillchain_api::planner::MAX_REASON_BYTES;
use skillchain_api::time::{Clocks, Timestamp};
use skillchain_api::Page;
use std::fmt;
use std::str::FromStr;

/// Why a call was refused, in words for the person at the peer CLI. The dispatcher prefixes the
/// function name, so messages read "SubmitPlan: request … is already PLANNED (tx …)".
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal(pub String);

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<StateError> for Refusal {
    fn from(e: StateError) -> Self {
        Refusal(e.to_string())
    }
}

/// Shorthand for building a refusal: `refuse!("request {id} does not exist")`.
#[macro_export]
macro_rules! refuse {
    ($($arg:tt)*) => {
        return Err($crate::contract::Refusal(format!($($arg)*)))
    };
}

pub type Outcome<T> = Result<T, Refusal>;

/// A chaincode: runs function `args[0]` with the remaining arguments.
#[async_trait]
pub trait Contract: Send + Sync {
    /// Ok: the response payload (JSON). Err: the message of the error response.
    async fn invoke(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Result<Vec<u8>, String>;
}

/// The arguments of one call, decoded strictly (Fabric hands them over as raw bytes).
pub struct Args<'a> {
    raw: &'a [Vec<u8>],
}

impl<'a> Args<'a> {
    /// Checks the count against the parameter names, which also make the message.
    pub fn expect(raw: &'a [Vec<u8>], names: &[&str]) -> Outcome<Args<'a>> {
        if raw.len() != names.len() {
            refuse!(
                "expects {} argument{} ({}), got {}",
                names.len(),
                if names.len() == 1 { "" } else { "s" },
                names.join(", "),
                raw.len()
            );
        }
        Ok(Args { raw })
    }

    /// Like [`Args::expect`], with the `optional` parameters after `required` left out or given.
    pub fn expect_optional(
        raw: &'a [Vec<u8>],
        required: &[&str],
        optional: &[&str],
    ) -> Outcome<Args<'a>> {
        if raw.len() < required.len() || raw.len() > required.len() + optional.len() {
            refuse!(
                "expects {} ({}) and optionally {}, got {}",
                required.len(),
                required.join(", "),
                optional.join(", "),
                raw.len()
            );
        }
        Ok(Args { raw })
    }

    /// Whether argument `index` (an optional one) was given.
    pub fn given(&self, index: usize) -> bool {
        index < self.raw.len()
    }

    /// Argument `index` as UTF-8 text.
    pub fn text(&self, index: usize, name: &str) -> Outcome<&'a str> {
        std::str::from_utf8(&self.raw[index]).map_err(|e| {
            Refusal(format!(
                "argument {name} is not valid UTF-8 (at byte {})",
                e.valid_up_to()
            ))
        })
    }

    /// Argument `index` as the text of JSON to be stored ([`check_stored_json`]).
    pub fn json_text(&self, index: usize, name: &str, max_bytes: usize) -> Outcome<&'a str> {
        let text = self.text(index, name)?;
        check_stored_json(name, text, max_bytes)?;
        Ok(text)
    }
}

/// Refuses JSON argument `name` that is to be stored when it is over `max_bytes` long or nested
/// over [`MAX_JSON_DEPTH`] deep; what it must hold is the caller's to parse.
pub fn check_stored_json(name: &str, text: &str, max_bytes: usize) -> Outcome<()> {
    if text.len() > max_bytes {
        refuse!(
            "{name} is {} bytes; at most {max_bytes} are accepted",
            text.len()
        );
    }
    let depth = json_depth(text);
    if depth > MAX_JSON_DEPTH {
        refuse!(
            "{name} nests arrays and objects {depth} deep; at most {MAX_JSON_DEPTH} levels are accepted: flatten it"
        );
    }
    Ok(())
}

/// The function name of a call, or a refusal when there is none.
pub fn function_name(args: &[Vec<u8>]) -> Result<String, String> {
    let first = args
        .first()
        .ok_or("no function name given (the first argument names the function)")?;
    String::from_utf8(first.clone()).map_err(|_| "the function name is not valid UTF-8".to_string())
}

/// Refuses a transaction stamped before `record_time`, the time of the record it acts on: a
/// client's clock set back must not reorder what the ledger already holds.
pub fn not_before(clocks: &Clocks, record_time: Timestamp, what: &str) -> Outcome<()> {
    if clocks.stamped < record_time {
        refuse!(
            "the proposal is stamped {}, before {what} ({record_time}); set the client's clock right (NTP) and submit again",
            clocks.stamped
        );
    }
    Ok(())
}

/// A reason to be stored: not empty (`what` says what it should say), at most
/// [`MAX_REASON_BYTES`].
pub fn check_reason<'a>(text: &'a str, what: &str) -> Outcome<&'a str> {
    let reason = text.trim();
    if reason.is_empty() {
        refuse!("the reason is empty; say {what}");
    }
    if reason.len() > MAX_REASON_BYTES {
        refuse!(
            "the reason is {} bytes; at most {MAX_REASON_BYTES} are accepted",
            reason.len()
        );
    }
    Ok(reason)
}

/// Serialises a result for the response payload.
pub fn json<T: Serialize>(value: &T) -> Outcome<Vec<u8>> {
    Ok(serde_json::to_vec(value).expect("results always serialise"))
}

/// Ids that become parts of keys: request ids (tx ids), robot ids, provider names.
pub fn check_id(kind: &str, id: &str) -> Outcome<()> {
    const MAX_ID_LEN: usize = 128;
    if id.is_empty() {
        refuse!("{kind} is empty");
    }
    if id.len() > MAX_ID_LEN {
        refuse!(
            "{kind} is {} bytes long; at most {MAX_ID_LEN} are allowed",
            id.len()
        );
    }
    if let Some(c) = id
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '@')))
    {
        refuse!("{kind} {id:?} contains {c:?}; use letters, digits, '-', '_', '.' or '@'");
    }
    Ok(())
}

/// Names as a refusal lists them: "a, b, c".
pub fn name_list<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    names.into_iter().collect::<Vec<_>>().join(", ")
}

/// Largest page a List function returns.
pub const MAX_PAGE_SIZE: u32 = 100;
/// Page size when the caller passes an empty one.
pub const DEFAULT_PAGE_SIZE: u32 = 20;

/// Parses a `pageSize` argument: empty for the default, else 1 to [`MAX_PAGE_SIZE`].
pub fn page_size(text: &str) -> Outcome<u32> {
    if text.trim().is_empty() {
        return Ok(DEFAULT_PAGE_SIZE);
    }
    match text.trim().parse::<u32>() {
        Ok(n) if (1..=MAX_PAGE_SIZE).contains(&n) => Ok(n),
        Ok(n) => refuse!("pageSize {n} is out of range: give 1 to {MAX_PAGE_SIZE}, or empty for {DEFAULT_PAGE_SIZE}"),
        Err(_) => refuse!("pageSize {text:?} is not a number: give 1 to {MAX_PAGE_SIZE}, or empty for {DEFAULT_PAGE_SIZE}"),
    }
}

/// A count argument `name` of a setting: empty (`None`) for the setting's `default`, else a whole
/// number 1 to `max`; `what` says in the refusal what the count is ("an epoch length").
pub fn count_argument<T>(
    (name, text): (&str, &str),
    what: &str,
    max: T,
    default: T,
) -> Outcome<Option<T>>
where
    T: FromStr + PartialOrd + From<u8> + fmt::Display + Copy,
{
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    match text.parse::<T>() {
        Ok(n) if (T::from(1)..=max).contains(&n) => Ok(Some(n)),
        _ => refuse!(
            "{name} {text:?} is not {what}: give 1 to {max}, or empty for the default {default}"
        ),
    }
}

/// Sets the count setting stored under `key` from its argument ([`count_argument`]): empty
/// deletes it, so that its default holds again. Answers the count in force.
pub async fn set_count<T>(
    ledger: &dyn TxContext,
    key: String,
    argument: (&str, &str),
    what: &str,
    (max, default): (T, T),
) -> Outcome<T>
where
    T: FromStr + PartialOrd + From<u8> + fmt::Display + Copy + Serialize,
{
    let count = count_argument(argument, what, max, default)?;
    let mut writes = WriteSet::default();
    match count {
        Some(n) => writes.put_json(key, &n),
        None => writes.delete(key),
    }
    writes.flush(ledger).await?;
    Ok(count.unwrap_or(default))
}

/// The arguments of a List function by status (`status`, `pageSize`, `bookmark`): the status
/// trimmed (empty: every status), the page size and the bookmark.
pub fn status_page_args<'a>(a: &Args<'a>) -> Outcome<(&'a str, u32, &'a str)> {
    let status = a.text(0, "status")?.trim();
    let size = page_size(a.text(1, "pageSize")?)?;
    Ok((status, size, a.text(2, "bookmark")?))
}

/// Calls `function` of chaincode `chaincode` with `args`, inside this transaction, and answers its
/// reply's payload. Its refusal refuses this call too: `refused`, then the callee's message.
pub async fn call_chaincode(
    ledger: &dyn TxContext,
    chaincode: &str,
    function: &str,
    args: &[&str],
    refused: &str,
) -> Outcome<Vec<u8>> {
    let reply = ledger
        .invoke_chaincode(chaincode, call_args(function, args))
        .await?;
    if reply.is_error() {
        refuse!("{refused}: {}", reply.message);
    }
    Ok(reply.payload)
}

/// [`call_chaincode`], its payload decoded as JSON; one that does not decode is refused as
/// `unreadable` and why.
pub async fn call_chaincode_json<T: DeserializeOwned>(
    ledger: &dyn TxContext,
    chaincode: &str,
    function: &str,
    args: &[&str],
    (refused, unreadable): (&str, &str),
) -> Outcome<T> {
    let payload = call_chaincode(ledger, chaincode, function, args, refused).await?;
    serde_json::from_slice(&payload).map_err(|e| Refusal(format!("{unreadable} ({e})")))
}

/// Every record stored under `object_type` and `attributes`, in key order, each decoded as `what`
/// ([`decode`]): one that does not decode refuses the call.
pub async fn decoded_all<T: DeserializeOwned>(
    ledger: &dyn TxContext,
    object_type: &str,
    attributes: &[&str],
    what: &str,
) -> Outcome<Vec<T>> {
    ledger
        .get_by_partial_key(object_type, attributes)
        .await?
        .iter()
        .map(|(_, bytes)| decode(what, bytes))
        .collect()
}

/// A page of every record stored under `object_type`, each decoded as `what`. A record that does
/// not decode is listed as unreadable, never fatal: one bad record costs only itself, not every
/// reader's page.
pub async fn decoded_page<T: DeserializeOwned>(
    ledger: &dyn TxContext,
    object_type: &str,
    what: &str,
    size: u32,
    bookmark: &str,
) -> Outcome<Page<T>> {
    let page = ledger
        .get_by_partial_key_page(object_type, &[], size, bookmark)
        .await?;
    let mut list = Page::new(Vec::new(), page.bookmark);
    for (key, bytes) in &page.entries {
        list.push(last_attribute(key), decode::<T>(what, bytes));
    }
    Ok(list)
}

/// Decodes a stored record; a failure means the ledger holds something this code did not write.
pub fn decode<T: DeserializeOwned>(what: &str, bytes: &[u8]) -> Outcome<T> {
    serde_json::from_slice(bytes).map_err(|e| Refusal(format!("stored {what} is unreadable ({e})")))
}
