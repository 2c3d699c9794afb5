//! What both contracts share: the dispatch interface, argument decoding, refusals, pagination.

use crate::ledger::{StateError, TxContext};
use async_trait::async_trait;
use serde::Serialize;
use skillchain_api::json::{json_depth, MAX_JSON_DEPTH};
use skillchain_api::planner::MAX_REASON_BYTES;
use skillchain_api::time::{Clocks, Timestamp};
use std::fmt;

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

/// Decodes a stored record; a failure means the ledger holds something this code did not write.
pub fn decode<T: serde::de::DeserializeOwned>(what: &str, bytes: &[u8]) -> Outcome<T> {
    serde_json::from_slice(bytes).map_err(|e| Refusal(format!("stored {what} is unreadable ({e})")))
}
