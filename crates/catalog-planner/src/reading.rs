//! What the words ask for: the work (mentions of skills, in the order the work is asked for),
//! how many objects, and whether a delivery ends the plan.

use crate::words::{
    is, next_content, number, participle, previous_content, stem, Word, AFTER, BEFORE,
    DELIVERY_ALONE, DELIVERY_VERBS, DETERMINERS, HOW, INTO, JOINERS, NEGATIONS, NOT_OBJECTS,
    PLACE_WORDS,
};
use crate::MAX_GAP;
use skillchain_plan::{Catalog, Conditions, Step};

/// Prepositions after which a word of a phrase is what the work is done to or by, not work
/// ("cut it to the right length", "a photo of its tag").
const PREPOSITIONS: &[&str] = &[
    "of", "to", "by", "in", "into", "on", "onto", "at", "for", "with", "from",
];
/// Forms of "to be" and modals that show a noun phrase is the subject of a new clause.
const AUXILIARIES: &[&str] = &[
    "is", "are", "was", "were", "be", "been", "should", "must", "can", "will", "has", "have",
    "needs", "gets",
];

/// A skill named in the text: the words `start..=end` (indices into the words).
#[derive(Debug, Clone)]
pub(crate) struct Mention {
    pub start: usize,
    pub end: usize,
    pub step: Step,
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

/// A noun for the work: the last word of a phrase of several words right after an article or
/// possessive ("its weight", "the barcode") names that phrase's skill, unless it follows a
/// preposition or a delivery verb, or other work comes before it in its part of the clause (then
/// it is what that work is done to: "photograph the barcode").
fn noun_for_work(
    words: &[Word],
    phrases: &[Phrase],
    i: usize,
    found: &[Mention],
) -> Option<(Step, usize)> {
    let w = &words[i];
    if w.filler || i == 0 || !words[i - 1].filler || words[i - 1].clause != w.clause {
        return None;
    }
    let phrase = phrases
        .iter()
        .find(|p| p.slots.len() >= 2 && p.slots.last().is_some_and(|s| s.contains(&w.stem)))?;
    let after_preposition = previous_content(words, i)
        .is_some_and(|j| is(&words[j], PREPOSITIONS) || is(&words[j], DELIVERY_VERBS));
    let start = part_start(words, i);
    if after_preposition || found.iter().any(|m| m.start >= start) {
        return None;
    }
    Some((phrase.step.clone(), i))
}

/// "How heavy is the box?": "how", an adjective of [`HOW`] and a form of "to be" later in the
/// clause name the skill of the phrase whose last word is the adjective's noun.
fn how_adjective(words: &[Word], phrases: &[Phrase], i: usize) -> Option<(Step, usize)> {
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
    is_asked.then(|| (phrase.step.clone(), i + 1))
}

/// Whether the work named at `start..=end` is negated: "don't cut it", but not "don't cut it
/// until it is weighed".
fn negated(words: &[Word], start: usize, end: usize) -> bool {
    previous_content(words, start).is_some_and(|j| is(&words[j], NEGATIONS))
        && !(end + 1..words.len())
            .take_while(|&j| words[j].clause == words[start].clause)
            .any(|j| words[j].stem == "until")
}

pub(crate) fn mentions(words: &[Word], phrases: &[Phrase]) -> Vec<Mention> {
    let mut out: Vec<Mention> = Vec::new();
    let mut i = 0;
    while i < words.len() {
        let best = phrases
            .iter()
            .enumerate()
            .filter_map(|(order, p)| match_at(p, words, i).map(|end| (p, end, order)))
            .min_by_key(|(p, _, order)| (std::cmp::Reverse(p.slots.len()), !p.own_name, *order))
            .map(|(p, end, _)| (p.step.clone(), end))
            .or_else(|| noun_for_work(words, phrases, i, &out))
            .or_else(|| how_adjective(words, phrases, i));
        let Some((step, end)) = best else {
            i += 1;
            continue;
        };
        if !negated(words, i, end) {
            out.push(Mention {
                start: i,
                end,
                step,
            });
        }
        i = end + 1;
    }
    out
}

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

/// Whether the noun phrase right after the "and" at `i` is the subject of a clause of its own
/// ("…, and the jar then taken to the pantry"; "the tote delivered to aisle 3"): a form of "to
/// be", a modal or a participle of a delivery verb follows it.
fn starts_a_clause(words: &[Word], i: usize) -> bool {
    for j in (i + 1..words.len())
        .take_while(|&j| words[j].clause == words[i].clause)
        .filter(|&j| !words[j].filler)
        .take(4)
    {
        let raw = words[j].lower();
        if AUXILIARIES.contains(&raw.as_str())
            || (is(&words[j], DELIVERY_VERBS) && participle(&words[j]))
        {
            return true;
        }
        if is(&words[j], PREPOSITIONS) || ["that", "which", "who"].contains(&raw.as_str()) {
            return false;
        }
    }
    false
}

/// How many objects the text names (see the crate documentation); `found` are all mentions of
/// work, `work` the steps they make.
pub(crate) fn objects(words: &[Word], found: &[Mention], work: &[Mention]) -> usize {
    let first_start = work.first().map_or(words.len(), |m| m.start);
    let second_start = work.get(1).map_or(words.len(), |m| m.start);
    let starts_work = |i: usize| found.iter().any(|m| m.start == i);
    let mut counted = None;
    for (i, w) in words.iter().enumerate() {
        let Some(n) = number(w) else {
            continue;
        };
        let right_after_first_work = work
            .first()
            .is_some_and(|m| previous_content(words, i) == Some(m.end));
        let next_names_objects = next_content(words, i).is_some_and(|j| {
            !is(&words[j], NOT_OBJECTS) && !is(&words[j], &["of"])
                || w.stem == "pair"
                || w.stem == "coupl"
        });
        // "cut two notches into the beam": marks made in one object.
        let marks = right_after_first_work
            && next_content(words, i)
                .and_then(|j| next_content(words, j))
                .is_some_and(|k| is(&words[k], INTO) && words.get(k + 1).is_some_and(|w| w.filler));
        if (i < first_start || right_after_first_work) && next_names_objects && !marks {
            counted = Some(n);
            break;
        }
    }
    let mut count = counted.unwrap_or(1);
    for (i, w) in words.iter().enumerate().take(second_start) {
        if w.stem != "and" {
            continue;
        }
        let Some(next) = words.get(i + 1).filter(|n| n.clause == w.clause) else {
            continue;
        };
        let joins_noun_phrases = if DETERMINERS.iter().any(|d| next.stem == stem(d)) && next.filler
            || next.stem == "another"
        {
            next_content(words, i).is_some_and(|j| !starts_work(j)) && !starts_a_clause(words, i)
        } else {
            let before: Vec<&str> = (0..i)
                .rev()
                .take_while(|&j| words[j].clause == w.clause)
                .filter(|&j| !words[j].filler)
                .take(3)
                .map(|j| words[j].stem.as_str())
                .collect();
            !next.filler && !starts_work(i + 1) && before.contains(&next.stem.as_str())
        };
        if joins_noun_phrases {
            count += 1;
        }
    }
    count
}

/// Whether the text after word `from` asks for the object to be carried somewhere: a delivery
/// verb with a place word after it in its clause that names a place — one with a word after it
/// ("to the dock"), or "back"/"off", which need none. A bare particle at the end of a clause
/// ("glue the label on") names no place.
pub(crate) fn delivery_after(words: &[Word], from: usize) -> bool {
    (from..words.len()).any(|i| {
        let w = &words[i];
        if !is(w, DELIVERY_VERBS) || w.filler {
            return false;
        }
        is(w, DELIVERY_ALONE)
            || (i + 1..words.len())
                .take_while(|&j| words[j].clause == w.clause)
                .filter(|&j| !words[j].filler)
                .any(|j| {
                    is(&words[j], PLACE_WORDS)
                        && (is(&words[j], &["back", "off"]) || next_content(words, j).is_some())
                })
    })
}
