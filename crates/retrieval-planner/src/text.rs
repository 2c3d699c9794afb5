//! The intent as words, and what the planner reads from them: the terms the similarity compares,
//! the work the text names, its number of objects and whether it asks for a delivery.

use crate::similarity::SKILL_TERM;
use skillchain_catalog_planner::{stem, CARDINALS, DELIVERY_VERBS};
use skillchain_plan::{Catalog, Conditions, Step};
use std::collections::{BTreeMap, BTreeSet};

/// The most words of a text the planner reads; a longer intent is refused, a longer example is
/// read up to here. It bounds the integer arithmetic of the similarity (see `similarity.rs`).
pub const MAX_WORDS: usize = 200;

/// Words with no meaning of their own for the comparison: articles, pronouns, prepositions,
/// auxiliaries, courtesy. Words of order ("first", "before", "once") are kept: they tell examples
/// of the same work in different orders apart.
#[rustfmt::skip]
const STOP: &[&str] = &[
    "the", "a", "an", "this", "these", "those", "that", "it", "its", "them", "they", "their",
    "i", "me", "my", "we", "us", "our", "you", "your", "he", "she", "his", "her", "s", "t",
    "to", "of", "in", "on", "at", "for", "from", "with", "by", "into", "onto", "up", "down",
    "out", "off", "over", "as", "and", "or", "but", "then", "so", "if", "than", "is", "are",
    "be", "been", "being", "was", "were", "do", "does", "did", "done", "has", "have", "had",
    "can", "could", "would", "will", "should", "must", "may", "might", "need", "please",
    "also", "just", "now", "next",
    "there", "here", "some", "any", "all", "each", "which", "what", "who", "how", "very",
    "ll", "ve", "re", "d", "m",
];
/// Words after which a word naming work names none ("don't cut it").
const NEGATIONS: &[&str] = &[
    "not", "don", "dont", "never", "without", "no", "doesn", "nor",
];
/// How many words before a work word a negation reaches.
const NEGATION_REACH: usize = 2;
/// Words other than the cardinals ([`CARDINALS`]) that count objects ("a pair of plates").
const COUNTING_WORDS: &[(&str, usize)] = &[("pair", 2), ("couple", 2)];
/// Words before a number that make it count objects wherever it stands ("weld these two plates").
const POINTING: &[&str] = &["these", "those", "the", "all"];
/// Words after a number that count pieces of one object or repetitions, not objects.
const NOT_OBJECTS: &[&str] = &[
    "half", "halves", "piece", "pieces", "side", "sides", "end", "ends", "time", "times",
];

/// One word of a text: as written (lower case) and as a stem.
#[derive(Debug, Clone)]
pub(crate) struct Word {
    pub lower: String,
    pub stem: String,
}

/// The words of `text` (runs of letters and digits), at most `limit` of them; `None` when it has
/// more.
pub(crate) fn words(text: &str, limit: usize) -> Option<Vec<Word>> {
    let mut out = Vec::new();
    for raw in text.split(|c: char| !c.is_alphanumeric()) {
        if raw.is_empty() {
            continue;
        }
        if out.len() == limit {
            return None;
        }
        let lower = raw.to_lowercase();
        let stem = stem(&lower);
        out.push(Word { lower, stem });
    }
    Some(out)
}

/// Which work skill each word names, by the catalog: a skill's own name or a one-word phrase
/// ("weigh"), or the last word of a longer phrase whose other words come before it in order, at
/// most [`PHRASE_GAP`] other words apart ("check the weight"; "saw it to length" names no
/// measuring). A work skill is one that changes nothing the conditions track (no effects). A
/// word two skills share names neither.
pub(crate) struct WorkWords {
    single: BTreeMap<String, Step>,
    /// Phrases of several words: each word's alternatives, and the skill.
    longer: Vec<(Vec<Vec<String>>, Step)>,
}

/// How many other words may stand between two words of a phrase.
const PHRASE_GAP: usize = 3;

impl WorkWords {
    pub fn new(catalog: &Catalog, conditions: &Conditions) -> WorkWords {
        let mut single: BTreeMap<String, BTreeSet<Step>> = BTreeMap::new();
        let mut longer = Vec::new();
        for robot in &catalog.robot_types {
            for skill in &robot.skills {
                let key = format!("{}:{}", robot.name, skill.name);
                if conditions
                    .skills
                    .get(&key)
                    .is_some_and(|c| !c.effects.is_empty())
                {
                    continue;
                }
                let step = Step::new(robot.name.clone(), skill.name.clone());
                single
                    .entry(stem(&skill.name))
                    .or_default()
                    .insert(step.clone());
                for phrase in &skill.phrases {
                    let slots: Vec<Vec<String>> = phrase
                        .split_whitespace()
                        .map(|slot| slot.split('|').map(stem).collect())
                        .collect();
                    match slots.as_slice() {
                        [] => {}
                        [one] => {
                            for word in one {
                                single.entry(word.clone()).or_default().insert(step.clone());
                            }
                        }
                        _ => longer.push((slots, step.clone())),
                    }
                }
            }
        }
        single.remove("");
        WorkWords {
            single: single
                .into_iter()
                .filter(|(_, steps)| steps.len() == 1)
                .filter_map(|(word, steps)| steps.into_iter().next().map(|s| (word, s)))
                .collect(),
            longer,
        }
    }

    /// The skill word `i` names, if one and only one.
    fn step(&self, words: &[Word], i: usize) -> Option<&Step> {
        if let Some(step) = self.single.get(&words[i].stem) {
            return Some(step);
        }
        let mut found = self
            .longer
            .iter()
            .filter(|(slots, _)| ends_at(slots, words, i))
            .map(|(_, step)| step);
        let first = found.next()?;
        found.all(|s| s == first).then_some(first)
    }

    /// The terms the similarity compares: a word naming work is its skill, so "weld" and "glue"
    /// are the same term; stop words are no term.
    pub fn terms(&self, words: &[Word]) -> BTreeSet<String> {
        (0..words.len())
            .filter(|&i| !STOP.contains(&words[i].lower.as_str()))
            .map(|i| match self.step(words, i) {
                Some(step) => format!("{SKILL_TERM}{step}"),
                None => words[i].stem.clone(),
            })
            .collect()
    }

    /// Where the text names work, and which, in text order; a word right after a negation names
    /// none.
    pub fn named(&self, words: &[Word]) -> Vec<(usize, Step)> {
        (0..words.len())
            .filter(|&i| {
                !words[i.saturating_sub(NEGATION_REACH)..i]
                    .iter()
                    .any(|w| NEGATIONS.contains(&w.lower.as_str()))
            })
            .filter_map(|i| self.step(words, i).map(|s| (i, s.clone())))
            .collect()
    }
}

/// Whether a phrase of several words ends at word `i`: its last word there, each earlier one
/// before the next at most [`PHRASE_GAP`] words apart.
fn ends_at(slots: &[Vec<String>], words: &[Word], i: usize) -> bool {
    let Some((last, earlier)) = slots.split_last() else {
        return false;
    };
    if !last.contains(&words[i].stem) {
        return false;
    }
    let mut at = i;
    for slot in earlier.iter().rev() {
        let from = at.saturating_sub(PHRASE_GAP + 1);
        match (from..at).rev().find(|&j| slot.contains(&words[j].stem)) {
            Some(j) => at = j,
            None => return false,
        }
    }
    true
}

/// The number of objects a number word gives: one right after "these"/"those"/"the"/"all", or
/// before the first word naming work, that does not count pieces or times ("both halves" and
/// "three times" count no objects; "cut two notches" counts marks, after the work).
pub(crate) fn objects(words: &[Word], named: &[(usize, Step)]) -> Option<usize> {
    let first_work = named.first().map_or(words.len(), |(i, _)| *i);
    words.iter().enumerate().find_map(|(i, w)| {
        let (_, count) = CARDINALS
            .iter()
            .chain(COUNTING_WORDS)
            .find(|(n, _)| *n == w.lower)?;
        let pointed = i > 0 && POINTING.contains(&words[i - 1].lower.as_str());
        let pieces = words
            .get(i + 1)
            .is_some_and(|next| NOT_OBJECTS.contains(&next.lower.as_str()));
        ((pointed || i < first_work) && !pieces).then_some(*count)
    })
}

/// Whether the text asks for a delivery: a carrying verb after the last word naming work
/// ("weigh it and send it off"); `None` when it names no work to be after.
pub(crate) fn delivery(words: &[Word], named: &[(usize, Step)]) -> Option<bool> {
    let (last, _) = named.last()?;
    Some(
        words[last + 1..]
            .iter()
            .any(|w| DELIVERY_VERBS.iter().any(|v| stem(v) == w.stem)),
    )
}
