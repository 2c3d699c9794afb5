//! Actions no skill does. Without a dictionary, a verb is known by where it stands: at the head
//! of a request ("Sand the frame", "…, then sand it", "could you sand it"), after "you" or a
//! request's "to" with an object after it ("I need you to sand the frame"), as a participle after "be" or after
//! "have it"/"get it" ("it must be sanded", "have it sanded"), or after "before"/"after"/"once"…
//! ("prior to sanding it"). A heading's verb (a clause before a colon, or the first sentence,
//! with work after it: "Archive the artifact: photograph it …") sums that work up and asks for
//! nothing. A word there that is neither part of a skill's phrase, nor a word of
//! the catalog, nor a word the planner knows to ask for no action ([`crate::words::KNOWN`], the
//! delivery verbs) asks for an action the fleet does not have.

use crate::reading::{part_start, Mention};
use crate::roles::LIGHT;
use crate::words::{
    first_of_clause, is, known, number, participle, previous_content, Word, AFTER, AUXILIARIES,
    BEFORE, JOINERS,
};

/// Words that may come before the verb of a request.
const LEAD: &[&str] = &[
    "please",
    "kindly",
    "now",
    "also",
    "just",
    "then",
    "next",
    "first",
    "firstly",
    "second",
    "finally",
    "lastly",
    "afterwards",
    "afterward",
    "again",
    "ok",
    "okay",
    "so",
    "and",
    "or",
    "but",
    "later",
];
/// Subjects and auxiliaries between a connective and its verb ("before you have cut it").
const SUBJECTS: &[&str] = &[
    "you", "we", "i", "they", "ve", "ll", "have", "can", "should", "must", "will", "do", "did",
];
/// Words before "to" that make what follows a request ("I need you to …", "remember to …"),
/// not a purpose ("paint it to protect the wood").
const TO_REQUEST: &[&str] = &[
    "you", "want", "need", "needs", "like", "remember", "sure", "forget", "have", "has", "had",
    "proceed", "try", "going", "ought", "ask", "please", "wish", "love",
];
/// Particles between a verb and its object ("sand down the frame").
const PARTICLES: &[&str] = &["up", "down", "off", "out", "away", "over"];

/// Whether an object follows word `i`: an article, pronoun or possessive ("the", "it", "its";
/// not the label "A"), or a number word, possibly after a particle or after "and" and another
/// verb.
fn followed_by_object(words: &[Word], i: usize) -> bool {
    let in_clause = |j: usize| words.get(j).filter(|w| w.clause == words[i].clause);
    let mut j = i + 1;
    // "photograph and paint it": two verbs share the object.
    if in_clause(j).is_some_and(|w| ["and", "or"].contains(&w.lower().as_str()))
        && in_clause(j + 1).is_some_and(|w| !w.filler)
    {
        j += 2;
    }
    if in_clause(j).is_some_and(|w| PARTICLES.contains(&w.lower().as_str())) {
        j += 1;
    }
    in_clause(j).is_some_and(|w| (w.filler && w.raw != "A") || number(w).is_some())
}

/// The first word of word `i`'s part of the clause after words that may lead a request, and
/// whether the part opens with a connective of time ("before you …", "once it …").
fn head_of_part(words: &[Word], i: usize) -> (usize, bool) {
    let end = |k: usize| k >= words.len() || words[k].clause != words[i].clause;
    let mut k = part_start(words, i);
    while !end(k) && LEAD.contains(&words[k].lower().as_str()) {
        k += 1;
    }
    let asks = ["could", "can", "would", "will"];
    if !end(k + 1) && asks.contains(&words[k].lower().as_str()) && words[k + 1].lower() == "you" {
        k += 2;
        while !end(k) && words[k].lower() == "please" {
            k += 1;
        }
    }
    let temporal =
        !end(k) && (is(&words[k], BEFORE) || is(&words[k], AFTER) || is(&words[k], &["while"]));
    if temporal {
        k += 1;
        while !end(k) && (words[k].lower() == "to" || SUBJECTS.contains(&words[k].lower().as_str()))
        {
            k += 1;
        }
    }
    (k, temporal)
}

/// Whether word `i` stands where a verb does (see the module documentation).
fn at_verb_place(words: &[Word], i: usize) -> bool {
    let (head, temporal) = head_of_part(words, i);
    let w = &words[i];
    let lower = w.lower();
    let prev = (i > 0 && words[i - 1].clause == w.clause).then(|| words[i - 1].lower());
    let prev = prev.as_deref();
    // The second half of a hyphenated verb stands where its first does ("shrink-wrap it").
    let head = if head + 1 == i && words[head].hyphen {
        i
    } else {
        head
    };
    if head == i && (followed_by_object(words, i) || (temporal && lower.ends_with("ing"))) {
        return true;
    }
    // "the robot should sand it", "the frame needs sanding".
    let modal = [
        "can", "could", "should", "must", "will", "would", "shall", "may", "might",
    ];
    if prev.is_some_and(|p| modal.contains(&p)) && followed_by_object(words, i) {
        return true;
    }
    let wanting = ["needs", "need", "requires", "require", "wants", "want"];
    if prev.is_some_and(|p| wanting.contains(&p)) && lower.ends_with("ing") {
        return true;
    }
    if participle(w) {
        if matches!(prev, Some("be" | "been" | "being")) {
            return true;
        }
        // "it must be cut, and afterwards stacked": it shares the "be" of its sentence.
        let shared_be = (0..i).any(|j| {
            words[j].sentence == w.sentence && matches!(words[j].lower().as_str(), "be" | "been")
        });
        if head == i && shared_be {
            return true;
        }
        if temporal && matches!(prev, Some("is" | "are" | "was" | "were" | "s")) {
            return true;
        }
        // "have it sanded", "get the frame sanded": an object between.
        let start = part_start(words, i);
        let causative = (start..i).rev().take(4).find(|&j| {
            ["get", "got", "have", "has", "had", "having", "getting"]
                .contains(&words[j].lower().as_str())
        });
        if causative.is_some_and(|j| j + 1 < i && words[j + 1].filler) {
            return true;
        }
    }
    let requested = matches!(prev, Some("to"))
        && i >= 2
        && (0..i - 1)
            .rev()
            .take_while(|&j| words[j].clause == w.clause)
            .find(|&j| !words[j].filler)
            .is_some_and(|j| TO_REQUEST.contains(&words[j].lower().as_str()));
    (requested || matches!(prev, Some("you"))) && followed_by_object(words, i)
}

/// Whether the verb at `i` only says how work that the text names is done: it is a verb of
/// [`LIGHT`] with the work after it in its part ("snap a photo", "determine its weight", "apply a
/// coat of paint"), or the work is its instrument ("secure the handle with glue", "fix it by
/// welding"), or it is a participle saying that the work its subject names is done ("once the
/// varnish has been applied"). Any other verb before the work acts on a thing of its own ("sand
/// the paint", "stitch the strap").
fn names_work(words: &[Word], i: usize, found: &[Mention]) -> bool {
    let part_end = (i + 1..words.len())
        .find(|&j| words[j].clause != words[i].clause || is(&words[j], JOINERS))
        .unwrap_or(words.len());
    let after = found
        .iter()
        .filter(|m| m.start > i && m.start < part_end)
        .any(|m| {
            (is(&words[i], LIGHT) && m.start <= i + 5)
                || previous_content(words, m.start).is_some_and(|j| {
                    ["with", "using", "by", "via", "through"].contains(&words[j].lower().as_str())
                })
        });
    let subject_done = participle(&words[i])
        && (0..i)
            .rev()
            .take_while(|&j| words[j].clause == words[i].clause)
            .find(|&j| !words[j].filler && !is(&words[j], AUXILIARIES))
            .is_some_and(|j| found.iter().any(|m| m.noun && m.end == j));
    after || subject_done
}

/// Words that open a clause continuing the one before it ("Sand the frame. Then scan it."):
/// that one was a step of its own, not a heading.
const CONTINUATIONS: &[&str] = &[
    "then",
    "next",
    "afterwards",
    "afterward",
    "also",
    "and",
    "later",
    "finally",
];

/// Whether clause `clause` heads the work after it: a heading clause ([`Word::heading`]) that
/// names no work itself, with work in the clauses after it, the next not continuing it. Its
/// verb sums that work up ("Recycle the electronics. Scan them, then cut them.") and asks for
/// nothing of its own. ("Sand the frame. Scan it." reads as a heading too: the text does not
/// say otherwise.)
fn heads_work(words: &[Word], clause: usize, found: &[Mention]) -> bool {
    let heading = words.iter().any(|w| w.clause == clause && w.heading);
    let in_it = found.iter().any(|m| words[m.start].clause == clause);
    let after = found.iter().any(|m| words[m.start].clause > clause);
    let continued = words
        .iter()
        .find(|w| w.clause > clause)
        .is_some_and(|w| CONTINUATIONS.contains(&w.lower().as_str()));
    heading && !in_it && after && !continued
}

/// The words, as written, that ask for an action no skill does, in text order, each once.
/// `found` are the work mentions, `catalog` the stems of every word of the catalog.
pub(crate) fn unsupported(words: &[Word], found: &[Mention], catalog: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for (i, w) in words.iter().enumerate() {
        let lower = w.lower();
        let candidate = lower.chars().count() >= 3
            && lower.chars().all(|c| c.is_alphabetic())
            && !lower.ends_with("ly")
            && !known(w)
            && !catalog.contains(&w.stem)
            && !w.is_name(first_of_clause(words, i))
            && !found.iter().any(|m| (m.start..=m.end).contains(&i));
        let heads_work = heads_work(words, w.clause, found);
        if !candidate || heads_work || !at_verb_place(words, i) {
            continue;
        }
        let negated = crate::roles::negated(words, i, i);
        if !negated
            && !names_work(words, i, found)
            && !out.iter().any(|o| o.to_lowercase() == lower)
        {
            out.push(w.raw.clone());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::short;

    #[test]
    fn a_verb_after_a_modal_or_a_gerund_after_needs_is_an_action() {
        for (intent, want) in [
            (
                "The robot should buff the lid, then weigh it.",
                "Unsupported \"buff\"",
            ),
            (
                "The hull needs scrubbing and a photo.",
                "Unsupported \"scrubbing\"",
            ),
            // Only light verbs say how named work is done.
            ("Capture an image of the kiln.", "F Photograph"),
            ("Draw a picture of the kiln.", "Unsupported \"Draw\""),
            ("Sand the paint off the lid.", "Unsupported \"Sand\""),
            (
                "After heat-sealing the bag, weigh it.",
                "Unsupported \"sealing\"",
            ),
            (
                "The lid has to be weighed and then buffed.",
                "Unsupported \"buffed\"",
            ),
        ] {
            assert_eq!(short(intent), want, "{intent}");
        }
    }

    #[test]
    fn carrying_that_is_negated_or_done_is_no_delivery() {
        for (intent, want) in [
            ("Weigh the crate that was delivered to bay 3.", "F Measure"),
            (
                "Weigh the crate but don't move it to the yard.",
                "F Measure",
            ),
            ("Weigh the crate and move it to the yard.", "F Measure T"),
            ("Weigh the cart, then wheel it to the yard.", "F Measure T"),
            ("Weigh the cart by the shipping door.", "F Measure"),
        ] {
            assert_eq!(short(intent), want, "{intent}");
        }
    }
}
