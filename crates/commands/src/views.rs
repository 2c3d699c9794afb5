//! Reading what the chaincodes answer: their JSON is `skillchain-api`'s types, and a reply this
//! skillchain cannot read is an error that names the function and shows the start of the reply.

use serde::Deserialize;

/// `bytes` as `T`, or an error that names what `function` answered.
pub fn parse<'a, T: Deserialize<'a>>(function: &str, bytes: &'a [u8]) -> anyhow::Result<T> {
    serde_json::from_slice(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{function} answered JSON this skillchain does not understand ({e}): {}",
            String::from_utf8_lossy(&bytes[..bytes.len().min(200)])
        )
    })
}
