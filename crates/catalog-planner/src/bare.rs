//! Nouns for work with no determiner, as hurried notes and lists write them: "weight of the
//! sack, please", "photo and weight for lot 17", "qr and weight on crate 7", "need length of the
//! shelves". The noun is the last word of a catalog phrase of several words ("weight" of "check
//! weight"), as `reading` reads it after a determiner; bare, it asks for its skill only where
//! English puts a request's noun:
//! - it opens its part of the clause (after courtesy words, a joiner, or a verb that only says
//!   work is wanted, "need", "get"), and
//! - what it is for follows it ("of"/"for"/"on" …, after at most one describing word: "qr code
//!   of the tote"), or it stands in a list of work ("photo and weight", "qr and weight"), and
//! - no verb of its own follows in its part ("length of the pipe is 3 m" states a length, "tag
//!   on the crate is torn" describes a tag).
//!
//! Anywhere else a bare noun of work names a thing ("tag the box", "weight limits apply") and
//! asks for nothing.

use crate::reading::{Mention, Phrase};
use crate::roles::LIGHT;
use crate::words::{is, known, Word, AUXILIARIES, JOINERS};

/// Words after the noun that say what the work is for.
const FOR: &[&str] = &["of", "for", "on", "from", "off"];
/// Words that may open a part before its noun ("please, weight of the sack").
const OPENERS: &[&str] = &["please", "kindly", "now", "also", "just", "quick", "urgent"];
/// Words after which a part asks about a time, not a thing: its verb ends the noun's part.
const TIME: &[&str] = &["before", "after", "once", "until", "when", "prior", "while"];

/// The phrase a word names work in as a noun: the last word of a phrase ("weight", "photo").
fn work_noun<'p>(word: &Word, phrases: &'p [Phrase]) -> Option<&'p Phrase> {
    phrases
        .iter()
        .find(|p| p.slots.last().is_some_and(|s| s.contains(&word.stem)))
}

/// Whether word `i` opens its part: nothing before it in its clause but [`OPENERS`], a joiner,
/// or a verb of [`LIGHT`].
fn opens_part(words: &[Word], i: usize) -> bool {
    let before = (0..i)
        .rev()
        .take_while(|&j| words[j].clause == words[i].clause);
    for j in before {
        let w = &words[j];
        if is(w, JOINERS) || is(w, LIGHT) {
            return true;
        }
        if !OPENERS.contains(&w.lower().as_str()) {
            return false;
        }
    }
    true
}

/// Whether a verb of its own follows word `i` in its part ("length of the pipe is 3 m").
fn own_verb_follows(words: &[Word], i: usize) -> bool {
    (i + 1..words.len())
        .take_while(|&j| {
            words[j].clause == words[i].clause
                && !is(&words[j], JOINERS)
                && !TIME.contains(&words[j].lower().as_str())
        })
        .any(|j| AUXILIARIES.contains(&words[j].lower().as_str()))
}

/// The step that the bare noun at `i` asks for, if it does (see the module documentation);
/// `found` are the mentions before it.
pub(crate) fn bare_noun(
    words: &[Word],
    phrases: &[Phrase],
    i: usize,
    found: &[Mention],
) -> Option<crate::Step> {
    let w = &words[i];
    let phrase = phrases
        .iter()
        .find(|p| p.slots.len() >= 2 && p.slots.last().is_some_and(|s| s.contains(&w.stem)))?;
    if w.filler || w.hyphen || !opens_part(words, i) || own_verb_follows(words, i) {
        return None;
    }
    let in_clause = |j: usize| words.get(j).filter(|n| n.clause == w.clause);
    // One describing word may follow ("qr code"): a word that is neither known nor of the work.
    let mut next = i + 1;
    if in_clause(next).is_some_and(|n| !n.filler && !known(n) && work_noun(n, phrases).is_none()) {
        next += 1;
    }
    let for_what = in_clause(next).is_some_and(|n| FOR.contains(&n.lower().as_str()));
    let listed_after = in_clause(next).is_some_and(|n| is(n, JOINERS))
        && in_clause(next + 1).is_some_and(|n| work_noun(n, phrases).is_some());
    let listed_before = i >= 2
        && is(&words[i - 1], JOINERS)
        && words[i - 1].clause == w.clause
        && found.iter().any(|m| m.end + 2 == i);
    (for_what || listed_after || listed_before).then(|| phrase.step.clone())
}

#[cfg(test)]
mod tests {
    use crate::check_short as check;

    #[test]
    fn a_bare_noun_for_work_asks_for_it_where_a_request_puts_it() {
        check(&[
            ("Weight of the drum, then paint it.", "F Measure T Paint"),
            ("Picture and length for bin 12.", "F Photograph Measure"),
            ("barcode and temperature on the keg", "F ScanQR Measure"),
            ("Need thickness of the slab now.", "F Measure"),
        ]);
    }

    #[test]
    fn a_bare_noun_that_names_a_thing_asks_for_nothing() {
        check(&[
            ("Length of the pipe is 3 m. Paint it.", "F Paint"),
            ("Weight limits apply on the ramp. Scan the box.", "F ScanQR"),
            ("Tag on the crate is torn; photograph it.", "F Photograph"),
        ]);
    }
}
