//! Reduced relative clauses: a past participle right after a noun phrase describes that noun
//! ("photograph the frame painted last week", "cut the beam stored behind the shed", "the drum
//! sent over from the shop has to be weighed"), and so does a clause of a subject and its verb
//! ("weigh the tray you cut this morning"). It reports work or carrying already done, so it asks
//! for nothing: not work, and not a delivery.
//!
//! English also puts a participle after a noun phrase when it asks for the work: after a verb of
//! causing or wanting ("get the sign painted", "the client wants the sign painted red") and in a
//! passive that shares its "be" with one before it ("can the tote be scanned and the tote
//! delivered to aisle 3?"). So the participle describes its noun only where the noun phrase is
//! the object of a verb that acts on it (a verb of work or of carrying), or the subject of a
//! clause whose own verb comes later ("… has to be weighed").

use crate::reading::Mention;
use crate::roles::determiner_before;
use crate::words::{is, known, participle, Word, AUXILIARIES, DELIVERY_VERBS, JOINERS};

/// Verbs of carrying and holding whose object a participle may describe ("take the crate left
/// at the gate").
const CARRY: &[&str] = &[
    "pick", "grab", "fetch", "collect", "retrieve", "lift", "haul",
];

/// Subjects that open a relative clause with no "that" after a noun ("the tray you cut").
const SUBJECTS: &[&str] = &["i", "we", "you", "they", "he", "she", "someone"];

/// Whether the verb at `i` opens a relative clause with no "that": a subject pronoun right
/// after a noun, then the verb ("weigh the tray you cut this morning", "the box we glued").
fn after_relative_subject(words: &[Word], i: usize) -> bool {
    let same = |j: usize| words[j].clause == words[i].clause;
    i >= 2
        && same(i - 2)
        && SUBJECTS.contains(&words[i - 1].lower().as_str())
        && !words[i - 2].filler
        && !known(&words[i - 2])
        && determiner_before(words, i - 2).is_some()
}

/// Whether the verb at `i` describes the noun phrase before it (see the module
/// documentation); `found` are the mentions of work before it.
pub(crate) fn describes(words: &[Word], i: usize, found: &[Mention]) -> bool {
    let w = &words[i];
    let same = |j: usize| words[j].clause == w.clause;
    if after_relative_subject(words, i) {
        return true;
    }
    if !participle(w) || i == 0 || !same(i - 1) {
        return false;
    }
    let noun = &words[i - 1];
    if noun.filler || known(noun) || is(noun, JOINERS) {
        return false;
    }
    let Some(d) = determiner_before(words, i - 1) else {
        return false;
    };
    if d == 0 || !same(d - 1) {
        // The subject of its clause: a verb of its own must come later.
        return (i + 1..words.len())
            .take_while(|&j| same(j) && !is(&words[j], JOINERS))
            .any(|j| AUXILIARIES.contains(&words[j].lower().as_str()));
    }
    let g = d - 1;
    let acts = found.iter().any(|m| m.end == g && !m.noun);
    let carries = (is(&words[g], DELIVERY_VERBS) && !participle(&words[g])) || is(&words[g], CARRY);
    acts || carries
}

#[cfg(test)]
mod tests {
    use crate::check_short as check;

    #[test]
    fn a_participle_after_the_object_describes_it() {
        check(&[
            ("Scan the lamp painted on Monday.", "F ScanQR"),
            ("Weigh the crate sent back by the client.", "F Measure"),
            ("Paint the bench stored in the barn.", "F Paint"),
            (
                "The stool glued last night has to be photographed.",
                "F Photograph",
            ),
            ("Photograph the slab they cut on Monday.", "F Photograph"),
        ]);
    }

    #[test]
    fn a_participle_asked_for_is_work() {
        check(&[
            ("Get the stool painted and weighed.", "F Paint T Measure"),
            (
                "Can the lamp be scanned and the lamp stored in bay 2?",
                "F ScanQR T",
            ),
            ("The boss wants the stool painted.", "F Paint"),
        ]);
    }
}
