//! What the words ask for: the work (mentions of skills, in the order the work is asked for),
//! how many objects, and whether a delivery ends the plan.

use crate::bare::bare_noun;
use crate::relative;
use crate::roles::{self, determiner_before, Use};
use crate::words::{
    is, next_content, participle, stem, Word, AFTER, BEFORE, DELIVERY_ALONE, DELIVERY_VERBS, HOW,
    JOINERS, PLACE_WORDS, PREPOSITIONS,
};
use crate::MAX_GAP;
use skillchain_plan::{Catalog, Conditions, Step};

/// A skill named in the text: the words `start..=end` (indices into the words).
#[derive(Debug, Clone)]
pub(crate) struct Mention {
    pub start: usize,
    pub end: usize,
    pub step: Step,
    /// Named by a noun ("a photo"), not a verb.
    pub noun: bool,
}

/// A phrase of a work skill: slots of alternative stems.
pub(crate) struct Phrase {
    pub slots: Vec<Vec<String>>,
    pub step: Step,
    pub own_name: bool,
}

pub(crate) fn phrases(catalog: &Catalog, conditions: &Conditions) -> Vec<Phrase> {
    let mut out = Vec::new();
    for robot in &catalog.robot_types {
        for skill in &robot.skills {
            if !crate::effects(conditions, &robot.name, &skill.name).is_empty() {
                continue;
            }
            let step = Step::new(robot.name.clone(), skill.name.clone());
            out.push(Phrase {
                slots: vec![vec![stem(&skill.name)]],
                step: step.clone(),
                own_name: true,
            });
            for phrase in &skill.phrases {
                let slots: Vec<Vec<String>> = phrase
                    .split_whitespace()
                    .map(|slot| {
                        slot.split('|')
                            .map(|alt| {
                                stem(
                                    &alt.chars()
                                        .filter(|c| c.is_alphanumeric())
                                        .collect::<String>(),
                                )
                            })
                            .filter(|alt| !alt.is_empty())
                            .collect::<Vec<_>>()
                    })
                    .filter(|slot| !slot.is_empty())
                    .collect();
                if !slots.is_empty() {
                    out.push(Phrase {
                        slots,
                        step: step.clone(),
                        own_name: false,
                    });
                }
            }
        }
    }
    out
}

/// The last word of `phrase` matched from `start` on, or `None`.
fn match_at(phrase: &Phrase, words: &[Word], start: usize) -> Option<usize> {
    let first = &words[start];
    if first.filler || !phrase.slots[0].contains(&first.stem) {
        return None;
    }
    let mut at = start;
    for slot in &phrase.slots[1..] {
        let mut skipped = 0;
        let mut next = at + 1;
        loop {
            let w = words.get(next)?;
            if w.clause != first.clause {
                return None;
            }
            if !w.filler && slot.contains(&w.stem) {
                break;
            }
            if !w.filler {
                skipped += 1;
                if skipped > MAX_GAP {
                    return None;
                }
            }
            next += 1;
        }
        at = next;
    }
    Some(at)
}

/// The first word of the part of the clause that word `i` is in: parts are joined by
/// [`JOINERS`] ("weigh it and then paint it").
pub(crate) fn part_start(words: &[Word], i: usize) -> usize {
    let mut j = i;
    while j > 0 && words[j - 1].clause == words[i].clause && !is(&words[j - 1], JOINERS) {
        j -= 1;
    }
    j
}

/// Verbs of moving a thing that, with a place after them, deliver it as the delivery verbs do
/// ("roll it to the back door", "load it onto the van").
const MOVING: &[&str] = &[
    "roll", "wheel", "drive", "push", "pull", "drag", "slide", "lift", "load", "unload", "forward",
    "route", "pass",
];

/// Verbs of sending that, like [`DELIVERY_ALONE`], need no place after them ("then ship it").
const SENT_ALONE: &[&str] = &["ship", "dispatch"];
/// Words that may open a delivery with no verb before its "to" ("then off to receiving").
const VERBLESS: &[&str] = &[
    "off",
    "back",
    "over",
    "straight",
    "right",
    "afterwards",
    "afterward",
    "next",
    "finally",
];
/// Words that may stand between "go" and its subject ("it should then go to aisle 3").
const BEFORE_GO: &[&str] = &[
    "can", "could", "should", "must", "will", "would", "may", "might", "then", "now", "has",
    "have", "to", "needs", "need", "also",
];

/// "it should go to aisle 3", "the sack goes back to the shelf": "go" with the object as its
/// subject carries it as a delivery verb does.
fn object_goes(words: &[Word], i: usize) -> bool {
    let same = |j: usize| words[j].clause == words[i].clause;
    if !is(&words[i], &["go"]) {
        return false;
    }
    let mut j = i;
    while j > 0 && same(j - 1) && BEFORE_GO.contains(&words[j - 1].lower().as_str()) {
        j -= 1;
    }
    j > 0
        && same(j - 1)
        && (["it", "they"].contains(&words[j - 1].lower().as_str())
            || determiner_before(words, j - 1).is_some())
}

/// A delivery with no verb after the work ("…, then to dock 4", "and then off to receiving",
/// "then back on the shelf"): a part of joiners and [`VERBLESS`] words only (at least one),
/// then "to"/"into"/"onto" (or "back" and a place word), then a place — a noun phrase, not a
/// verb with its object ("to protect the wood" is a purpose).
fn verbless_delivery(words: &[Word], from: usize, found: &[Mention]) -> bool {
    let in_clause = |a: usize, j: usize| words.get(j).filter(|n| n.clause == words[a].clause);
    (from.max(1)..words.len()).any(|i| {
        let back = words[i - 1].lower() == "back" && is(&words[i], PLACE_WORDS);
        if !back && !is(&words[i], &["to", "into", "onto"]) {
            return false;
        }
        let start = part_start(words, i);
        let lead = |j: usize| is(&words[j], JOINERS) || is(&words[j], VERBLESS);
        let Some(k) = next_content(words, i) else {
            return false;
        };
        let noun = in_clause(i, i + 1).is_some_and(|n| n.filler)
            || (!crate::words::known(&words[k])
                && !found.iter().any(|m| m.start == k)
                && !in_clause(k, k + 1).is_some_and(|n| n.filler));
        let joined = start > 0 && words[start - 1].clause == words[i].clause && lead(start - 1);
        (start < i || joined) && (start..i).all(lead) && noun
    })
}

/// How a candidate mention was found.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A phrase read forwards, of this many words.
    Phrase(usize),
    /// The last word of a phrase of several words, standing for it ("its weight").
    Noun,
    /// A phrase of two words read backwards ("a weight check", "its length is confirmed").
    Reversed,
    /// "how heavy is …".
    How,
    /// A noun for work with no determiner that [`crate::bare`] reads as asking for it.
    Bare,
}

/// A noun for the work: the last word of a phrase of several words ("its weight", "the
/// barcode") names that phrase's skill; [`roles::noun_use`] says whether it asks for it.
fn noun_for_work(words: &[Word], phrases: &[Phrase], i: usize) -> Option<(Step, usize, Kind)> {
    let w = &words[i];
    if w.filler || determiner_before(words, i).is_none() {
        return None;
    }
    let phrase = phrases
        .iter()
        .find(|p| p.slots.len() >= 2 && p.slots.last().is_some_and(|s| s.contains(&w.stem)))?;
    Some((phrase.step.clone(), i, Kind::Noun))
}

/// A phrase of two words read backwards, the noun first, within [`MAX_GAP`] words of its part:
/// a compound ("barcode check", "weight check") or a passive ("its length is confirmed").
fn reversed(words: &[Word], phrases: &[Phrase], i: usize) -> Option<(Step, usize, Kind)> {
    let w = &words[i];
    if w.filler {
        return None;
    }
    phrases
        .iter()
        .filter(|p| p.slots.len() == 2 && p.slots[1].contains(&w.stem))
        .find_map(|p| {
            let mut skipped = 0;
            for (j, n) in words.iter().enumerate().skip(i + 1) {
                if n.clause != w.clause || is(n, JOINERS) {
                    return None;
                }
                if p.slots[0].contains(&n.stem) {
                    return Some((p.step.clone(), j, Kind::Reversed));
                }
                if !n.filler {
                    skipped += 1;
                    if skipped > MAX_GAP {
                        return None;
                    }
                }
            }
            None
        })
}

/// "How heavy is the box?": "how", an adjective of [`HOW`] and a form of "to be" later in the
/// clause name the skill of the phrase whose last word is the adjective's noun.
fn how_adjective(words: &[Word], phrases: &[Phrase], i: usize) -> Option<(Step, usize, Kind)> {
    let next = words.get(i + 1).filter(|n| n.clause == words[i].clause)?;
    if words[i].lower() != "how" {
        return None;
    }
    let noun = HOW.iter().find(|(adj, _)| next.lower() == *adj)?.1;
    let is_asked = (i + 2..words.len())
        .take_while(|&j| words[j].clause == words[i].clause)
        .any(|j| ["is", "are", "was", "were", "s"].contains(&words[j].lower().as_str()));
    let phrase = phrases
        .iter()
        .find(|p| p.slots.len() >= 2 && p.slots.last().is_some_and(|s| s.contains(&stem(noun))))?;
    is_asked.then(|| (phrase.step.clone(), i + 1, Kind::How))
}

/// How the candidate at `start..=end` is used ([`roles`]), and whether it is a noun.
fn use_of(
    words: &[Word],
    (start, end, kind): (usize, usize, Kind),
    found: &[Mention],
    catalog: &[String],
) -> (Use, bool) {
    if roles::negated(words, start, end) {
        return (Use::Negated, false);
    }
    if relative::describes(words, start, found)
        || roles::asks_about(words, start)
        || roles::thanked_for(words, start)
        || roles::reported_doing(words, start)
    {
        return (Use::Done, false);
    }
    match kind {
        Kind::How | Kind::Bare => (Use::Work, true),
        Kind::Reversed => (roles::tense(words, end), !participle(&words[end])),
        Kind::Phrase(1) | Kind::Noun => {
            // A bare noun after a preposition other than "to" ("a coat of paint", "with glue").
            let after_preposition = start > 0
                && words[start - 1].clause == words[start].clause
                && is(&words[start - 1], PREPOSITIONS)
                && words[start - 1].lower() != "to";
            // Followed by its own object, it is a verb ("take the parcel scan its code"; "hold
            // off on painting the fence").
            let object_next = words
                .get(end + 1)
                .is_some_and(|n| n.filler && n.clause == words[end].clause);
            let gerund = words[end].lower().ends_with("ing");
            // After "what"/"which" it names a thing asked about ("what colour is it?").
            let asked = start > 0
                && words[start - 1].clause == words[start].clause
                && ["what", "which", "whose"].contains(&words[start - 1].lower().as_str());
            match determiner_before(words, start).filter(|_| !object_next) {
                _ if asked && kind == Kind::Phrase(1) => (Use::Object, true),
                Some(d) => (roles::noun_use(words, (end, d), found, catalog), true),
                None if after_preposition && !(gerund && object_next) => {
                    (roles::noun_use(words, (end, start), found, catalog), true)
                }
                None => (roles::tense(words, end), false),
            }
        }
        Kind::Phrase(_) => (roles::tense(words, start), false),
    }
}

/// The work the text asks for, in text order: every phrase of a work skill, noun for work and
/// "how …" question that [`roles`] reads as asking for work. `catalog` is every stem of the
/// catalog; why the text leaves a use open is added to `unclear`.
pub(crate) fn mentions(
    words: &[Word],
    phrases: &[Phrase],
    catalog: &[String],
    unclear: &mut Vec<String>,
) -> Vec<Mention> {
    let mut out: Vec<Mention> = Vec::new();
    let mut i = 0;
    while i < words.len() {
        let best = phrases
            .iter()
            .enumerate()
            .filter_map(|(order, p)| match_at(p, words, i).map(|end| (p, end, order)))
            .min_by_key(|(p, _, order)| (std::cmp::Reverse(p.slots.len()), !p.own_name, *order))
            .map(|(p, end, _)| (p.step.clone(), end, Kind::Phrase(p.slots.len())))
            .or_else(|| reversed(words, phrases, i))
            .or_else(|| noun_for_work(words, phrases, i))
            .or_else(|| how_adjective(words, phrases, i))
            .or_else(|| bare_noun(words, phrases, i, &out).map(|step| (step, i, Kind::Bare)));
        let Some((step, end, kind)) = best else {
            i += 1;
            continue;
        };
        match use_of(words, (i, end, kind), &out, catalog) {
            (Use::Work, noun) => out.push(Mention {
                start: i,
                end,
                step,
                noun,
            }),
            (Use::Unclear(why), _) => unclear.push(why),
            _ => {}
        }
        i = end + 1;
    }
    out
}

/// Whether the carrying verb at `i` asks for a delivery: a delivery verb with a place word after
/// it in its clause that names a place — one with a word after it ("to the dock"), or
/// "back"/"off", which need none — or a verb of [`DELIVERY_ALONE`]. A bare particle at the end
/// of a clause ("glue the label on") names no place.
fn delivers(words: &[Word], i: usize, found: &[Mention]) -> bool {
    let w = &words[i];
    // Carrying that is negated, already done or a noun asks for none ("the crate that was
    // delivered to bay 3", "don't move it to the yard", "the loading dock", "the beam stored in
    // the shed").
    if !(is(w, DELIVERY_VERBS) || is(w, MOVING) || object_goes(words, i))
        || w.filler
        || roles::negated(words, i, i)
        || roles::tense(words, i) == Use::Done
        || determiner_before(words, i).is_some()
        || relative::describes(words, i, found)
    {
        return false;
    }
    is(w, DELIVERY_ALONE)
        || is(w, SENT_ALONE)
        || (i + 1..words.len())
            .take_while(|&j| words[j].clause == w.clause)
            .filter(|&j| !words[j].filler)
            .any(|j| {
                is(&words[j], PLACE_WORDS)
                    && (is(&words[j], &["back", "off"]) || next_content(words, j).is_some())
            })
}

/// Whether word `i` stands in a clause that opens with "before"/"prior to" ("before it is sent
/// to the lab, weigh it"): what it asks for comes after the work of the other clauses.
fn in_before_clause(words: &[Word], i: usize) -> bool {
    words
        .iter()
        .enumerate()
        .filter(|(_, w)| w.clause == words[i].clause)
        .find(|(_, w)| !is(w, JOINERS) && !is(w, &["just", "please"]))
        .is_some_and(|(j, w)| j <= i && is(w, BEFORE))
}

/// Whether word `i` waits for work named after it: "after"/"once"/"when" follows it in its
/// sentence, with work after that in the connective's clause ("deliver the crate to bay 4 after
/// weighing it").
fn waits_for_work(words: &[Word], i: usize, found: &[Mention]) -> bool {
    (i + 1..words.len())
        .take_while(|&p| words[p].sentence == words[i].sentence && words[p].lower() != "then")
        .filter(|&p| is(&words[p], AFTER))
        .any(|p| {
            found
                .iter()
                .any(|m| m.start > p && words[m.start].clause == words[p].clause)
        })
}

/// Whether the text asks for the object to be carried somewhere after its work: a delivery
/// ([`delivers`]) after word `from` (the last work), in a clause opening with "before" anywhere
/// ("before the crate is shipped to Leeds, scan it"), or waiting for work after it ("ship it
/// once it is weighed"). `found` are the mentions of work.
pub(crate) fn delivery_after(words: &[Word], from: usize, found: &[Mention]) -> bool {
    (0..words.len()).any(|i| {
        (i >= from || in_before_clause(words, i) || waits_for_work(words, i, found))
            && delivers(words, i, found)
    }) || verbless_delivery(words, from, found)
}

#[cfg(test)]
mod tests {
    use crate::check_short as check;

    #[test]
    fn a_delivery_asked_for_in_a_before_clause_ends_the_plan() {
        check(&[
            (
                "Before the lamp is carried to the porch, photograph it.",
                "F Photograph T",
            ),
            (
                "Prior to shipping the urn to Oslo, weigh it.",
                "F Measure T",
            ),
            ("Weigh the urn, then off to the kiln room.", "F Measure T"),
            ("scan the urn then back on shelf 2", "F ScanQR T"),
            ("weigh urn then to bay 6", "F Measure T"),
            ("Weigh the urn; it can then go to the porch.", "F Measure T"),
            ("Paint the urn, then ship it.", "F Paint T"),
            ("Paint the urn, to protect the glaze.", "F Paint"),
            ("Paint the urn in the yard.", "F Paint"),
            ("Carry the urn to bay 4 once it is glued.", "F Join T"),
            // Carrying to be done before the work is the fetch.
            ("After it is moved to bay 2, weigh the urn.", "F Measure"),
        ]);
    }
}
