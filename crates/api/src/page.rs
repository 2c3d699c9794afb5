//! One page of a List function (`ListRequests`, `ListJobs`, `ListRobots`).

use serde::{Deserialize, Serialize};
use std::fmt::Display;

/// One page of a List function, as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Page<T> {
    pub items: Vec<T>,
    #[serde(default)]
    pub fetched_count: usize,
    /// Records of the page that could not be read, with why: listed, never fatal, so that one
    /// bad record costs only itself and not every reader's page.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unreadable: Vec<UnreadableRecord>,
    /// Pass it back as `bookmark` for the next page; empty on the last page.
    pub bookmark: String,
}

/// A stored record a List function skipped.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct UnreadableRecord {
    pub id: String,
    pub reason: String,
}

impl<T> Page<T> {
    pub fn new(items: Vec<T>, bookmark: String) -> Self {
        Page {
            fetched_count: items.len(),
            items,
            unreadable: Vec::new(),
            bookmark,
        }
    }

    /// Adds the record `id` read as `read`, or notes it unreadable with the error's text.
    pub fn push<E: Display>(&mut self, id: &str, read: Result<T, E>) {
        self.fetched_count += 1;
        match read {
            Ok(item) => self.items.push(item),
            Err(reason) => self.unreadable.push(UnreadableRecord {
                id: id.to_string(),
                reason: reason.to_string(),
            }),
        }
    }
}
