//! How a word of a skill's phrase is used where it stands. Only two uses ask for the work: a
//! verb ("paint it", "it must be painted", "once it is painted") and a noun for the work ("a coat
//! of paint", "its weight", "the lamp needs a photo"). The others ask for nothing:
//! - part of what is worked on or carried: after other work in its part ("photograph the saw
//!   blade", "weigh the sack of bolts"), before a noun it describes ("the paint booth", "the
//!   painted box"), the object of a verb of carrying or of a verb no skill does ("bring the tape",
//!   "stitch the strap"), the subject of a verb other than "be done" ("the weld needs a photo");
//! - work already done: after "been", "is/was", a subject pronoun ("who painted it?"),
//!   "already", or in a question asking about a state ("was it weighed?") — unless a connective
//!   of time says it is still to be done ("once it has been cut");
//! - negated: a negation before it in its part, carried over "or"/"nor" ("don't cut or paint
//!   it"), not over "don't forget to"; "too cold to paint" says it is not to be done.
//!
//! Where English leaves the use open ("a can of paint": a thing, or work?; "if it has been
//! painted"), the use is [`Use::Unclear`] and the planner refuses rather than guess.

use crate::reading::Mention;
use crate::words::{
    is, known, next_content, number, previous_content, Word, AUXILIARIES, DELIVERY_VERBS, JOINERS,
    NEGATIONS, PLACE_WORDS,
};

/// How a mention of work is used (see the module documentation).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Use {
    Work,
    Object,
    Done,
    Negated,
    /// Why the text does not say whether it asks for the work.
    Unclear(String),
}

/// Words that start a noun phrase.
const DETERMINERS: &[&str] = &[
    "the", "a", "an", "its", "their", "this", "these", "those", "his", "her", "our", "my", "your",
    "another", "some", "each", "every", "any", "one",
];
/// Determiners after which a noun is new: work to be done ("take a photo").
const INDEFINITE: &[&str] = &["a", "an", "another", "some"];
/// Connectives of time: what follows them is work to be done, whatever its tense.
const TIME: &[&str] = &[
    "after", "once", "until", "when", "before", "prior", "while", "as", "till",
];
/// Connectives that make the work a condition, which the planner cannot check.
const CONDITIONS: &[&str] = &["if", "unless", "whether"];
/// Subjects whose verb in the past tense reports work done ("we painted it", "who cut it?").
const SUBJECTS: &[&str] = &[
    "i", "we", "they", "he", "she", "who", "someone", "somebody", "you", "everyone", "anyone",
];
/// Verbs that, after a negation, cancel it ("don't forget to weigh it").
const UNNEGATE: &[&str] = &["forget", "fail", "hesitate", "neglect", "omit"];
/// Verbs of carrying and holding: what they take is an object ("bring the tape").
const CARRY: &[&str] = &[
    "pick", "grab", "fetch", "collect", "retrieve", "lift", "load", "unload", "hold", "gather",
    "drag", "slide", "push", "pull", "roll", "lower", "raise", "lay", "haul",
];
/// Verbs of carrying that also make work of a new noun ("take a photo", "get its weight").
const CARRY_OR_MAKE: &[&str] = &["take", "get", "grab"];
/// Verbs no skill is named by that only say how the work named after them is done ("snap a
/// photo", "determine its weight", "apply a coat").
pub(crate) const LIGHT: &[&str] = &[
    "snap",
    "shoot",
    "capture",
    "apply",
    "add",
    "perform",
    "conduct",
    "determine",
    "establish",
    "ascertain",
    "document",
    "gauge",
    "estimate",
    "slap",
    "run",
    "do",
    "make",
    "give",
    "need",
    "appreciate",
    "require",
    "want",
    "like",
    "request",
    "get",
    "take",
    "obtain",
];
/// Participles that say that the work their subject names is done ("the paint has been
/// applied").
const DONE_WORK: &[&str] = &[
    "applied",
    "done",
    "finished",
    "completed",
    "added",
    "performed",
    "carried",
    "made",
    "taken",
    "conducted",
    "complete",
    "over",
];
/// Participles that say that the work their subject names is wanted ("a photo is needed").
const WANTED: &[&str] = &["needed", "required", "wanted", "requested", "expected"];
/// Verbs in the past that report the work after them as done ("we finished cutting the planks",
/// "we did the welding yesterday").
const DID: &[&str] = &["did", "finished", "completed", "stopped"];
/// Nouns before "of" that say how much work, not what holds the thing ("a layer of paint").
const AMOUNTS: &[&str] = &[
    "layer", "bit", "touch", "dab", "couple", "few", "set", "series", "round", "splash", "lick",
];

fn lower_is(w: &Word, list: &[&str]) -> bool {
    list.contains(&w.lower().as_str())
}

/// Whether word `j` is a determiner: one of [`DETERMINERS`], a number word, or the "s" of a
/// possessive ("the door's tag"; not "it's").
fn determiner(words: &[Word], j: usize) -> bool {
    let w = &words[j];
    if lower_is(w, DETERMINERS) || number(w).is_some() {
        return true;
    }
    w.lower() == "s"
        && j > 0
        && !lower_is(
            &words[j - 1],
            &[
                "it", "that", "what", "there", "here", "who", "he", "she", "let",
            ],
        )
}

/// The determiner that starts the noun phrase word `i` stands in, if any: right before it, or
/// before up to two describing words ("a quick scan", "a new tag scan") unless `i` is a
/// participle or a gerund ("the sign painted red" is no noun phrase).
pub(crate) fn determiner_before(words: &[Word], i: usize) -> Option<usize> {
    let same = |j: usize| words[j].clause == words[i].clause;
    let lower = words[i].lower();
    let verb_form = lower.ends_with("ed") || lower.ends_with("ing");
    let mut j = i;
    for skipped in 0..3 {
        if j == 0 || !same(j - 1) {
            return None;
        }
        j -= 1;
        if determiner(words, j) {
            return Some(j);
        }
        let describing = !words[j].filler && !known(&words[j]) && !words[j].raw.is_empty();
        if verb_form || skipped == 2 || !describing {
            return None;
        }
    }
    None
}

/// Whether a negation stands before word `start` in its part of the clause (carried over
/// "or"/"nor", stopped by other joiners and by connectives of time), not cancelled by "don't
/// forget to" nor by "until" after the work ("don't paint it until it is weighed").
pub(crate) fn negated(words: &[Word], start: usize, end: usize) -> bool {
    let clause = words[start].clause;
    let mut j = start;
    let mut cancelled = false;
    while j > 0 && words[j - 1].clause == clause {
        j -= 1;
        let w = &words[j];
        let lower = w.lower();
        if lower_is(w, TIME) || lower_is(w, CONDITIONS) {
            return false;
        }
        if is(w, JOINERS) && !["or", "nor"].contains(&lower.as_str()) {
            return false;
        }
        if is(w, UNNEGATE) {
            cancelled = true;
        }
        let two_words = words.get(j + 1).map(Word::lower);
        // "too cold to paint": the work is said not to be done.
        let too = lower == "too" && j + 3 == start && words[j + 2].lower() == "to";
        let negation = (is(w, NEGATIONS) && !w.filler)
            || too
            || lower == "t"
            || (lower == "instead" && two_words.as_deref() == Some("of"))
            || (lower == "rather" && two_words.as_deref() == Some("than"));
        if negation {
            let until = (end + 1..words.len())
                .take_while(|&k| words[k].clause == clause)
                .any(|k| ["until", "till", "before"].contains(&words[k].lower().as_str()));
            return !cancelled && !until && !until_clause_before(words, start);
        }
    }
    false
}

/// Whether the work at `i` stands in a question about it rather than a request for it: about
/// who does it ("which robot does the painting?", "who welds the frames here?": opened by
/// "who"/"which" with no modal of request, "can", "could", "will", "would", before the work;
/// with one it is a request, "who can take a snapshot of the gnome?"), about why, when or where
/// ("why was it painted?", "when can the frame be welded?"), or asking for advice ("should I
/// weld it?").
pub(crate) fn asks_about(words: &[Word], i: usize) -> bool {
    let w = &words[i];
    let Some(first) = (0..=i).find(|&j| words[j].sentence == w.sentence) else {
        return false;
    };
    let second = words
        .get(first + 1)
        .filter(|n| n.sentence == w.sentence)
        .map(Word::lower);
    let opening = words[first].lower();
    let who = ["who", "which"].contains(&opening.as_str())
        && !(first..i).any(|j| lower_is(&words[j], &["can", "could", "will", "would"]));
    let why = opening == "why"
        || (["when", "where"].contains(&opening.as_str())
            && second.as_deref().is_some_and(|s| {
                AUXILIARIES.contains(&s) || s == "do" || s == "does" || s == "did"
            }));
    let advice = ["should", "shall"].contains(&opening.as_str())
        && second.as_deref().is_some_and(|s| ["i", "we"].contains(&s));
    w.question && (who || why || advice)
}

/// Whether the work at `i` is reported done by a verb of [`DID`] with its subject before it
/// ("we finished cutting the planks", "the robots did a great job welding the frame"); not
/// after a connective of time ("once you have finished cutting them, …").
pub(crate) fn reported_doing(words: &[Word], i: usize) -> bool {
    let same = |j: usize| words[j].clause == words[i].clause;
    let did = (i.saturating_sub(4)..i).find(|&j| same(j) && lower_is(&words[j], DID));
    let subject = did.is_some_and(|j| {
        j > 0 && same(j - 1) && {
            let s = &words[j - 1];
            SUBJECTS.contains(&s.lower().as_str())
                || lower_is(s, &["just", "already"])
                || (!known(s) && !s.filler)
        }
    });
    subject && opener(words, i) != Some("time")
}

/// Whether the work at `i` is thanked for ("thanks for painting the shed"): done already.
pub(crate) fn thanked_for(words: &[Word], i: usize) -> bool {
    i >= 2
        && words[i - 1].lower() == "for"
        && (i.saturating_sub(4)..i - 1)
            .any(|j| words[j].clause == words[i].clause && is(&words[j], &["thanks", "thank"]))
}

/// Whether a clause before word `i` in its sentence opens with "until"/"till" ("until it is
/// weighed, don't paint it"): a negation after it only says when the work may be done.
fn until_clause_before(words: &[Word], i: usize) -> bool {
    (0..i).any(|j| {
        words[j].sentence == words[i].sentence
            && words[j].clause < words[i].clause
            && crate::words::first_of_clause(words, j)
            && lower_is(&words[j], &["until", "till"])
    })
}

/// The sub-part before word `p`: back to its clause's start, a joiner or a connective; and the
/// connective if one opens it.
fn opener(words: &[Word], p: usize) -> Option<&'static str> {
    let clause = words[p].clause;
    let mut j = p;
    while j > 0 && words[j - 1].clause == clause {
        j -= 1;
        let w = &words[j];
        if lower_is(w, TIME) {
            return Some("time");
        }
        if lower_is(w, CONDITIONS) {
            return Some("condition");
        }
        if is(w, JOINERS) {
            return None;
        }
    }
    None
}

/// Whether the verb at `p` reports work done rather than asking for it (see the module
/// documentation): [`Use::Done`], [`Use::Work`], or [`Use::Unclear`] under a condition.
pub(crate) fn tense(words: &[Word], p: usize) -> Use {
    let w = &words[p];
    let lower = w.lower();
    if lower.ends_with("ing") {
        return Use::Work;
    }
    let same = |j: usize| words[j].clause == w.clause;
    let prev = (p > 0 && same(p - 1)).then(|| words[p - 1].lower());
    let before_prev = (p > 1 && same(p - 2)).then(|| words[p - 2].lower());
    let past = lower.ends_with("ed") || lower.ends_with("en") || lower.ends_with("wn");
    let after_be = matches!(
        prev.as_deref(),
        Some("been" | "is" | "are" | "was" | "were")
    ) || (prev.as_deref() == Some("s")
        && matches!(
            before_prev.as_deref(),
            Some("it" | "that" | "what" | "there")
        ));
    let reported = (past && prev.as_deref().is_some_and(|p| SUBJECTS.contains(&p)))
        || prev.as_deref() == Some("who");
    let already = (p.saturating_sub(3)..p).any(|j| same(j) && words[j].lower() == "already");
    let first = (0..p).rev().take_while(|&j| same(j)).last();
    let asked_about = first.is_some_and(|f| {
        let opening = words[f].lower();
        let subject = words.get(f + 1).map(Word::lower);
        let about_done = ["was", "were", "is", "are", "did", "has", "had"]
            .contains(&opening.as_str())
            || (opening == "have" && subject.is_some_and(|s| SUBJECTS.contains(&s.as_str())));
        // "did it weigh …?", "does it weigh …?": asks whether, in any tense.
        let whether = w.question && ["did", "does"].contains(&opening.as_str());
        (about_done && past) || whether
    }) && !(first.unwrap_or(p)..p).any(|j| words[j].lower() == "be");
    if !(after_be || reported || already || asked_about) {
        return Use::Work;
    }
    if prev.as_deref() == Some("been") && before_prev.as_deref() == Some("having") {
        return Use::Unclear(format!(
            "\"having been {}\" may report work done or ask for it first",
            w.raw
        ));
    }
    match opener(words, p) {
        Some("time") => Use::Work,
        Some(_) => Use::Unclear(format!(
            "{:?} is asked for only under a condition, which the planner cannot check",
            w.raw
        )),
        None => Use::Done,
    }
}

/// The word that governs the noun phrase starting at determiner `d`: the first word before it
/// that is not a filler, past one noun phrase in between ("give the drawer a quick scan").
fn governor(words: &[Word], d: usize) -> Option<usize> {
    let g = previous_content(words, d)?;
    let w = &words[g];
    let plain = !known(w) && number(w).is_none();
    if plain {
        if let Some(d2) = determiner_before(words, g) {
            return previous_content(words, d2).or(Some(g));
        }
    }
    Some(g)
}

/// What the noun phrase of the mention `start..=end` (determiner `d`) does as a subject: the work
/// when its verb says the work is done or wanted ("the paint has been applied", "a photo is
/// needed"), else it is what the verb is about ("the weld needs a photo").
fn as_subject(words: &[Word], end: usize) -> Use {
    // Its verb: the first auxiliary in its part, past words that describe it ("the welding on
    // the gate is done").
    let part = (end + 1..words.len()).take_while(|&j| {
        words[j].clause == words[end].clause
            && !is(&words[j], JOINERS)
            && !lower_is(&words[j], TIME)
    });
    let Some(next) = part
        .filter(|&j| !words[j].filler)
        .take(6)
        .find(|&j| lower_is(&words[j], AUXILIARIES) || lower_is(&words[j], &["needs", "need"]))
    else {
        return Use::Work;
    };
    let verb = (next..words.len())
        .take_while(|&j| words[j].clause == words[end].clause)
        .find(|&j| lower_is(&words[j], DONE_WORK) || lower_is(&words[j], WANTED));
    match verb {
        Some(p) if lower_is(&words[p], WANTED) => Use::Work,
        Some(p) => tense(words, p),
        None => Use::Object,
    }
}

/// A noun for work after "of": the same work's object after a noun for work ("a photo of the
/// weld"), work after an amount ("a layer of paint"), else what a container or batch holds —
/// clear when the phrase is worked on, carried or a subject, unclear otherwise ("a can of
/// paint").
fn after_of(words: &[Word], of: usize, end: usize, found: &[Mention]) -> Use {
    let Some(head) = previous_content(words, of) else {
        return Use::Work;
    };
    if found.iter().any(|m| m.end == head) {
        return Use::Object;
    }
    if is(&words[head], AMOUNTS) {
        return Use::Work;
    }
    let subject = next_content(words, end).is_some_and(|n| lower_is(&words[n], AUXILIARIES));
    let held = determiner_before(words, head)
        .and_then(|d| governor(words, d))
        .is_some_and(|g| {
            is(&words[g], DELIVERY_VERBS)
                || is(&words[g], CARRY)
                || found.iter().any(|m| m.end == g)
                || !known(&words[g])
        });
    if subject || held {
        Use::Object
    } else {
        Use::Unclear(format!(
            "\"{} of {}\" may name a thing or work",
            words[head].raw, words[end].raw
        ))
    }
}

/// Whether words `from..=to` are of one clause with no joiner or connective of time between.
fn open_between(words: &[Word], from: usize, to: usize) -> bool {
    words[from].clause == words[to].clause
        && (from + 1..to).all(|j| !is(&words[j], JOINERS) && !lower_is(&words[j], TIME))
}

/// How the noun for work ending at `end` after determiner `d` is used (see the module
/// documentation); `found` are the mentions before it, `catalog` every stem of the catalog.
pub(crate) fn noun_use(
    words: &[Word],
    (end, d): (usize, usize),
    found: &[Mention],
    catalog: &[String],
) -> Use {
    let describes = words[end].hyphen
        || words.get(end + 1).is_some_and(|n| {
            n.clause == words[end].clause
                && !n.filler
                && !known(n)
                && number(n).is_none()
                && !catalog.contains(&n.stem)
                && !n.is_name(false)
        });
    if describes {
        return Use::Object;
    }
    if found
        .iter()
        .any(|m| m.end < d && open_between(words, m.end, d))
    {
        return Use::Object;
    }
    let Some(g) = governor(words, d) else {
        return as_subject(words, end);
    };
    let gw = &words[g];
    if lower_is(gw, &["please", "kindly", "just", "also", "now"]) || lower_is(gw, TIME) {
        return as_subject(words, end);
    }
    if is(gw, JOINERS) {
        // A list: of nouns for work ("a photo and its weight", "weigh it and a photo"), or of
        // the objects of a verb of work ("weigh the box and the tape").
        let before = previous_content(words, g);
        let listed = found.iter().any(|m| m.noun && Some(m.end) == before);
        let worked = found.iter().any(|m| {
            !m.noun
                && m.end < g
                && open_between(words, m.end, g)
                && (m.end + 1..g).any(|j| !words[j].filler)
        });
        let new = lower_is(&words[d], INDEFINITE) || number(&words[d]).is_some();
        return if listed || !worked || new {
            Use::Work
        } else {
            Use::Object
        };
    }
    if gw.lower() == "of" {
        return after_of(words, g, end, found);
    }
    if lower_is(gw, &["with", "using", "by", "via", "through", "for"]) {
        return Use::Work;
    }
    let indefinite = lower_is(&words[d], INDEFINITE)
        || number(&words[d]).is_some()
        || lower_is(&words[d], &["its", "their", "his", "her"]);
    if is(gw, CARRY_OR_MAKE) && indefinite {
        return Use::Work;
    }
    if is(gw, DELIVERY_VERBS) || is(gw, CARRY) || lower_is(gw, PLACE_WORDS) {
        return Use::Object;
    }
    if lower_is(gw, AUXILIARIES) || is(gw, LIGHT) {
        return Use::Work;
    }
    if catalog.contains(&gw.stem) || !known(gw) {
        return Use::Object;
    }
    Use::Work
}

#[cfg(test)]
mod tests {
    use crate::check_short as check;

    #[test]
    fn a_skill_word_in_what_is_worked_on_or_carried_asks_for_nothing() {
        check(&[
            ("Photograph the saw blade.", "F Photograph"),
            ("Weigh the jar of rivets.", "F Measure"),
            ("Cut the tape, then weigh it.", "F Cut T Measure"),
            ("Bring the cushion to the paint booth.", "F"),
            (
                "Scan the box, then weigh the cut pieces.",
                "F ScanQR Measure",
            ),
            ("The weld seam needs a photo.", "F Photograph"),
            ("The weld needs a snapshot.", "F Photograph"),
            ("Stitch the strap and weigh it.", "Unsupported \"Stitch\""),
        ]);
    }

    #[test]
    fn a_noun_for_work_asks_for_it_in_lists_after_light_verbs_and_as_done_work() {
        check(&[
            (
                "Give the shelf a quick scan and then a coat of enamel.",
                "F ScanQR T Paint",
            ),
            (
                "A tag scan and a coat of lacquer, please.",
                "F ScanQR T Paint",
            ),
            ("I need its height and a snapshot.", "F Measure Photograph"),
            ("Determine the temperature of the kiln.", "F Measure"),
            (
                "Photograph the stool once the varnish has been applied.",
                "F Paint T Photograph",
            ),
        ]);
    }

    #[test]
    fn work_already_done_is_not_asked_for() {
        check(&[
            ("The lamp has been painted. Photograph it.", "F Photograph"),
            ("We welded the frame yesterday; now weigh it.", "F Measure"),
            ("Was the trunk weighed?", "NoWork"),
            ("Who cut the fence post?", "NoWork"),
            ("Thank you for weighing the sacks!", "NoWork"),
            ("The welding of the rail is complete.", "NoWork"),
            ("We did the painting on Monday; scan the rail.", "F ScanQR"),
            ("They finished trimming the rail. Weigh it.", "F Measure"),
            (
                "Once you've finished trimming the rail, weigh it.",
                "F Cut T Measure",
            ),
            ("A snapshot of the rail is needed.", "F Photograph"),
            ("Which arm does the welding in this shop?", "NoWork"),
            ("Who weighs the parcels on Mondays?", "NoWork"),
            ("Who can weigh the parcel for me?", "F Measure"),
            ("Did the arm cut the slab?", "NoWork"),
            ("Does Iris weigh the bins on Fridays?", "NoWork"),
            ("Why is the urn being cut?", "NoWork"),
            ("Where should the urn be weighed?", "NoWork"),
            ("Should we glue the urn?", "NoWork"),
            ("What paint was used on the urn?", "NoWork"),
            ("The panel is already painted, so just scan it.", "F ScanQR"),
            (
                "Photograph the lamp once it has been painted.",
                "F Paint T Photograph",
            ),
        ]);
    }

    #[test]
    fn a_negation_covers_its_part_and_or_but_not_dont_forget() {
        check(&[
            ("Don't cut or paint the plank; just weigh it.", "F Measure"),
            ("Don't forget to weigh the plank.", "F Measure"),
            (
                "The plank must not be painted, only photographed.",
                "F Photograph",
            ),
            ("Weigh the plank instead of cutting it.", "F Measure"),
            ("The glue is too wet to photograph the seam.", "NoWork"),
            ("Nothing should be cut here. Take a photo.", "F Photograph"),
            (
                "Till its tag is scanned, don't weld the hasp.",
                "F ScanQR T Join",
            ),
        ]);
    }

    #[test]
    fn what_english_leaves_open_is_refused() {
        check(&[
            ("A tin of varnish for the shelf, please.", "Unclear"),
            ("If the crate has been scanned, weigh it.", "Unclear"),
            ("Having been cut, the rod must be weighed.", "Unclear"),
        ]);
    }
}
