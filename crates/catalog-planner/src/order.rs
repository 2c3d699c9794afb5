//! The order the work is asked for, which English need not write it in: "… first", "before X,
//! Y", "Y after X", "before that".

use crate::reading::Mention;
use crate::words::{is, next_content, Word, AFTER, BEFORE};

/// The mentions in the order the work is asked for ("… first", "before …,", "Y after X").
pub(crate) fn in_order(words: &[Word], mut found: Vec<Mention>) -> Vec<Mention> {
    // "Y after X", "Y once X", "don't Y until X": X, then Y.
    let mut i = 0;
    while i + 1 < found.len() {
        let (a, b) = (&found[i], &found[i + 1]);
        let after = (a.end + 1..b.start).find(|&j| is(&words[j], AFTER));
        let swap = after.is_some_and(|j| {
            words[j].clause == words[b.start].clause
                && next_content(words, j).is_some_and(|k| !is(&words[k], &["that", "which"]))
        });
        if swap {
            found.swap(i, i + 1);
            i += 2;
        } else {
            i += 1;
        }
    }
    // "Before X, Y" and "prior to X, Y": the clause that starts so goes after the one that
    // follows.
    if let Some(first) = found.first() {
        let clause = words[first.start].clause;
        let opens_with_before = words
            .iter()
            .find(|w| w.clause == clause && !w.filler)
            .is_some_and(|w| is(w, BEFORE));
        if opens_with_before {
            let split = found
                .iter()
                .position(|m| words[m.start].clause != clause)
                .unwrap_or(found.len());
            found.rotate_left(split);
        }
    }
    // "… X first": X goes to the front.
    let first_marked = found.iter().position(|m| {
        let stop = found
            .iter()
            .find(|n| n.start > m.end)
            .map_or(words.len(), |n| n.start);
        (m.end + 1..stop)
            .any(|j| words[j].stem == "first" && words[j].clause == words[m.end].clause)
    });
    if let Some(at) = first_marked {
        let marked = found.remove(at);
        found.insert(0, marked);
    }
    found.dedup_by(|b, a| a.step == b.step);
    found
}
