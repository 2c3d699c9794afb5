//! The order the work is asked for, which English need not write it in:
//! - "Before X, Y" and "prior to X, Y", in any sentence: Y, then X.
//! - "Before that, Y" (also "this", "doing so", "then"): Y goes before the work of the sentence
//!   before (or of the clauses before it in its own sentence); "before anything else, Y": first.
//! - "Y after/once/until/when X": X, then Y — Y being the work before the connective in its
//!   sentence, back to a "then". Where that is several steps each with its own object ("scan
//!   the tag and paint the lid after weighing it"), which of them must wait is unclear.
//! - "first", "beforehand": the work it follows ("weigh it first") or, right before work,
//!   precedes ("but first weigh it") goes to the front.
//!
//! - "before or after": the order is left open (or asked for), which is unclear.
//!
//! A skill named twice in a row is then one step.

use crate::reading::Mention;
use crate::words::{is, next_content, Word, AFTER, BEFORE, JOINERS, NEGATIONS};

/// Words after "before" that point back at the work already named ("before that").
const BACK: &[&str] = &["that", "this", "then", "so"];
/// Words after "before" that mean all the other work ("before anything else").
const ALL: &[&str] = &["anything", "everything", "all", "any"];
/// Words that make the work next to them come first.
const FIRST: &[&str] = &["first", "firstly", "beforehand", "initially"];
/// Words that may open a clause before its connective ("but before that").
const LEADS: &[&str] = &[
    "but", "and", "so", "just", "also", "then", "please", "oh", "ok",
];

/// Moves the mentions `moved` (indices into the mentions) right before the first of `before`,
/// keeping their own order.
fn move_before(order: &mut Vec<usize>, moved: &[usize], before: &[usize]) {
    if moved.is_empty() || before.is_empty() {
        return;
    }
    order.retain(|k| !moved.contains(k));
    let at = order
        .iter()
        .position(|k| before.contains(k))
        .unwrap_or(order.len());
    for (n, &k) in moved.iter().enumerate() {
        order.insert(at + n, k);
    }
}

/// The first word of clause `clause` after [`LEADS`].
fn opening(words: &[Word], clause: usize) -> Option<usize> {
    words
        .iter()
        .enumerate()
        .filter(|(_, w)| w.clause == clause)
        .find(|(_, w)| !LEADS.contains(&w.lower().as_str()))
        .map(|(j, _)| j)
}

/// "Before X, Y", "before that, Y", "before anything else, Y" (see the module documentation).
fn before_clauses(words: &[Word], found: &[Mention], order: &mut Vec<usize>) {
    let clauses: Vec<usize> = {
        let mut c: Vec<usize> = words.iter().map(|w| w.clause).collect();
        c.dedup();
        c
    };
    let in_clause = |c: usize| -> Vec<usize> {
        (0..found.len())
            .filter(|&k| words[found[k].start].clause == c)
            .collect()
    };
    for &c in &clauses {
        let Some(q) = opening(words, c).filter(|&q| is(&words[q], BEFORE)) else {
            continue;
        };
        let sentence = words[q].sentence;
        let mut r = q + 1;
        while words
            .get(r)
            .is_some_and(|w| ["to", "doing"].contains(&w.lower().as_str()) && w.clause == c)
        {
            r += 1;
        }
        let pointer = words.get(r).filter(|w| w.clause == c).map(Word::lower);
        let pointer_ends = words.get(r + 1).is_none_or(|w| w.clause != c)
            || found.iter().any(|m| m.start == r + 1);
        let back = pointer.as_deref().is_some_and(|p| BACK.contains(&p)) && pointer_ends;
        let all = pointer.as_deref().is_some_and(|p| ALL.contains(&p));
        let own = in_clause(c);
        let later: Vec<usize> = (0..found.len())
            .filter(|&k| {
                let w = &words[found[k].start];
                w.clause > c && w.sentence == sentence
            })
            .collect();
        if back || all {
            let moved = if own.is_empty() { later } else { own };
            let earlier: Vec<usize> = (0..found.len())
                .filter(|&k| {
                    let w = &words[found[k].start];
                    let in_sentence_before = w.sentence == sentence && w.clause < c;
                    let sentence_before = w.sentence + 1 == sentence
                        && !found.iter().any(|m| {
                            words[m.start].sentence == sentence && words[m.start].clause < c
                        });
                    all && w.clause < c || in_sentence_before || sentence_before
                })
                .collect();
            move_before(order, &moved, &earlier);
        } else if !own.is_empty() {
            move_before(order, &later, &own);
        }
    }
}

/// Whether a connective of time ("before", "after", "once" …) stands among words `from..to`.
fn connective_between(words: &[Word], from: usize, to: usize) -> bool {
    (from..to).any(|j| is(&words[j], BEFORE) || is(&words[j], AFTER))
}

/// Whether a negation stands before word `p` in its clause ("don't photograph it before it is
/// painted": the work waits, as with "until").
fn negation_before(words: &[Word], p: usize) -> bool {
    (0..p)
        .rev()
        .take_while(|&j| words[j].clause == words[p].clause)
        .any(|j| (is(&words[j], NEGATIONS) && !words[j].filler) || words[j].lower() == "t")
}

/// A clause that opens with a connective of time and holds another ("before you paint it and
/// after you weld it, …"): which work comes where is unclear.
fn mixed_connectives(words: &[Word]) -> Option<String> {
    let mut clauses: Vec<usize> = words.iter().map(|w| w.clause).collect();
    clauses.dedup();
    clauses.into_iter().find_map(|c| {
        let o = opening(words, c).filter(|&o| is(&words[o], BEFORE) || is(&words[o], AFTER))?;
        let end = (o..words.len())
            .take_while(|&j| words[j].clause == c)
            .last()?;
        connective_between(words, o + 1, end + 1).then(|| {
            format!(
                "the clause opening with {:?} holds another connective of time",
                words[o].raw
            )
        })
    })
}

/// Whether a "then" stands among words `from..to`.
fn then_between(words: &[Word], from: usize, to: usize) -> bool {
    (from..to).any(|j| words[j].lower() == "then")
}

/// "Y after/once/until/when X" (see the module documentation); the error says why it is
/// unclear.
fn after_connectives(
    words: &[Word],
    found: &[Mention],
    order: &mut Vec<usize>,
) -> Result<(), String> {
    let waits =
        |p: usize| is(&words[p], AFTER) || (is(&words[p], BEFORE) && negation_before(words, p));
    for p in (0..words.len()).filter(|&p| waits(p)) {
        if next_content(words, p).is_some_and(|k| is(&words[k], &["that", "which"])) {
            continue;
        }
        let w = &words[p];
        // A clause joined on by "and" keeps its connective to itself ("weld it, and paint it
        // after …"); one opening with "but" restricts the work before it ("…, but only after").
        let joined_on = words
            .iter()
            .find(|x| x.clause == w.clause)
            .is_some_and(|x| is(x, &["and", "plus"]));
        let sub: Vec<usize> = (0..found.len())
            .filter(|&k| {
                let m = &found[k];
                m.start > p
                    && words[m.start].clause == w.clause
                    && !then_between(words, p, m.start)
                    && !connective_between(words, p + 1, m.start)
            })
            .collect();
        let main: Vec<usize> = (0..found.len())
            .filter(|&k| {
                let m = &found[k];
                m.end < p
                    && words[m.start].sentence == w.sentence
                    && !then_between(words, m.end, p)
                    && (!joined_on || words[m.start].clause == w.clause)
            })
            .collect();
        if sub.is_empty() || main.is_empty() {
            continue;
        }
        let steps = main.iter().map(|&k| &found[k].step);
        let distinct = steps.clone().any(|s| *s != found[main[0]].step);
        let own_objects = main.windows(2).any(|pair| {
            (found[pair[0]].end + 1..found[pair[1]].start)
                .any(|j| !words[j].filler && !is(&words[j], JOINERS))
        });
        if distinct && own_objects {
            return Err(format!(
                "which of the work before {:?} must wait for the work after it",
                w.raw
            ));
        }
        move_before(order, &sub, &main);
    }
    Ok(())
}

/// "first", "beforehand": the mention it marks (see the module documentation).
fn marked_first(words: &[Word], found: &[Mention]) -> Option<usize> {
    let j = (0..words.len()).find(|&j| is(&words[j], FIRST) && j > 0)?;
    if let Some(k) = next_content(words, j) {
        if let Some(next) = found.iter().position(|m| m.start == k) {
            return Some(next);
        }
    }
    found
        .iter()
        .rposition(|m| m.end < j && words[m.end].clause == words[j].clause)
}

/// "before or after", "after or before": the text leaves the order open, or asks for it.
fn order_left_open(words: &[Word]) -> Option<String> {
    let connective = |w: &Word| is(w, BEFORE) || is(w, AFTER);
    words
        .windows(3)
        .find(|w| connective(&w[0]) && is(&w[1], &["or", "nor"]) && connective(&w[2]))
        .map(|w| format!("\"{} or {}\" leaves the order open", w[0].raw, w[2].raw))
}

/// The mentions in the order the work is asked for (see the module documentation), or why it is
/// unclear.
pub(crate) fn in_order(words: &[Word], found: Vec<Mention>) -> Result<Vec<Mention>, String> {
    if let Some(why) = order_left_open(words).or_else(|| mixed_connectives(words)) {
        return Err(why);
    }
    let mut order: Vec<usize> = (0..found.len()).collect();
    before_clauses(words, &found, &mut order);
    after_connectives(words, &found, &mut order)?;
    if let Some(k) = marked_first(words, &found) {
        let all = order.clone();
        move_before(&mut order, &[k], &all);
    }
    let mut out: Vec<Mention> = order.into_iter().map(|k| found[k].clone()).collect();
    out.dedup_by(|b, a| a.step == b.step);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::check_short as check;

    #[test]
    fn before_clauses_anywhere_and_before_that() {
        check(&[
            (
                "Weigh the kettle. Before you paint it, photograph it.",
                "F Measure Photograph T Paint",
            ),
            (
                "Paint the kettle. Before that, weigh it.",
                "F Measure T Paint",
            ),
            (
                "Paint the kettle, but before doing so scan its tag.",
                "F ScanQR T Paint",
            ),
            (
                "Cut the rail and paint it. Before anything else, weigh it.",
                "F Measure T Cut Paint",
            ),
        ]);
    }

    #[test]
    fn work_after_a_connective_waits_for_the_work_it_names() {
        check(&[
            (
                "Photograph and weigh the lamp after painting it.",
                "F Paint T Photograph Measure",
            ),
            (
                "Scan the lamp, then paint it after weighing it.",
                "F ScanQR Measure T Paint",
            ),
            (
                "Scan the tag and paint the lid after weighing it.",
                "Unclear",
            ),
            ("Weigh the urn, before or after gluing it.", "Unclear"),
            (
                "Weigh the urn after cutting it and before painting it.",
                "F Cut T Measure T Paint",
            ),
            (
                "Cut the urn, and weigh it once it is glued.",
                "F Cut Join T Measure",
            ),
            (
                "Don't scan the urn before it is weighed.",
                "F Measure ScanQR",
            ),
            (
                "After you cut the urn and before you paint it, weigh it.",
                "Unclear",
            ),
            (
                "Hold off on gluing the lid until it's been weighed.",
                "F Measure T Join",
            ),
        ]);
    }

    #[test]
    fn first_marks_the_work_next_to_it() {
        check(&[
            ("Paint the stool, but first weigh it.", "F Measure T Paint"),
            ("Paint the stool; weigh it beforehand.", "F Measure T Paint"),
            ("Paint the stool and weigh it first.", "F Measure T Paint"),
        ]);
    }
}
