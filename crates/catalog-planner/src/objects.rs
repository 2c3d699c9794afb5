//! How many objects the text names: one, plus what a number word counts and what "and" joins
//! (see the crate documentation).

use crate::reading::Mention;
use crate::words::{
    is, known, next_content, number, participle, previous_content, stem, Word, AUXILIARIES,
    DELIVERY_VERBS, DETERMINERS, INTO, JOINERS, NOT_OBJECTS, PREPOSITIONS,
};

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

/// A number word's role: the count of the objects the text names, or none ("two coats", "a
/// two-litre jug", "three photos", "at four points", "one of the two boxes").
fn counts_objects(words: &[Word], i: usize, nouns: &[String]) -> bool {
    let w = &words[i];
    if w.hyphen {
        return false;
    }
    let Some(j) = next_content(words, i) else {
        return false;
    };
    let next = &words[j];
    if w.stem == "pair" || w.stem == "coupl" {
        return true;
    }
    // "two of the crates" counts them, "one of the two crates" does not; "a photo of the two
    // vases" does.
    let of = |k: usize| previous_content(words, k).filter(|&p| words[p].lower() == "of");
    if let Some(p) = of(i) {
        return previous_content(words, p).is_some_and(|c| {
            ["each", "all", "every"].contains(&words[c].lower().as_str())
                || nouns.contains(&words[c].stem)
        });
    }
    if next.lower() == "of" {
        return words
            .get(j + 1)
            .is_some_and(|n| n.filler && n.clause == next.clause);
    }
    !is(next, NOT_OBJECTS) && !nouns.contains(&next.stem)
}

/// Words that may stand between a determiner's place and its count ("all four sacks").
const PREDETERMINERS: &[&str] = &["all"];
/// Determiners after which digits count the plural noun that follows ("these 2 stools").
const COUNTED_AFTER: &[&str] = &[
    "the", "these", "those", "all", "its", "their", "our", "your",
];
/// Colours: words after a verb of painting that name no object ("paint it red and blue").
const COLOURS: &[&str] = &[
    "red", "blue", "green", "yellow", "black", "white", "grey", "gray", "orange", "purple", "pink",
    "brown", "silver", "gold", "beige", "navy", "teal", "cream", "ivory", "maroon",
];

/// A count written in digits: only right after a determiner or the first work's verb and before a
/// plural noun ("these 2 stools", "all 4 sacks", "the 3 crates", "cut 2 planks"); anywhere else digits are labels, amounts or times
/// ("crate 4", "at 9 am", "20 kg", "1000 times"), and at most two of them count.
fn digits(words: &[Word], i: usize, work: &[Mention]) -> Option<usize> {
    let w = &words[i];
    if w.raw.len() > 2 || !w.raw.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let same = |j: usize| words.get(j).filter(|n| n.clause == w.clause);
    // Or right after a verb, as hurried notes and context write it ("cut 2 planks", "the
    // delivery had 4 crates"): the verb of the first work, or a word the planner knows that is
    // no preposition nor number.
    let after_verb = work.first().is_some_and(|m| m.end + 1 == i && !m.noun)
        || (i > 0
            && same(i - 1).is_some_and(|p| {
                known(p) && !p.filler && !is(p, PREPOSITIONS) && number(p).is_none()
            }));
    let after_determiner = after_verb
        || i > 0 && same(i - 1).is_some_and(|p| COUNTED_AFTER.contains(&p.lower().as_str()));
    let plural = same(i + 1).is_some_and(|n| n.lower().ends_with('s') && n.stem != n.lower());
    (after_determiner && plural)
        .then(|| w.raw.parse().ok())
        .flatten()
}

/// The word before `i` that is neither a filler nor a predeterminer ("all", "each of").
fn before_count(words: &[Word], i: usize) -> Option<usize> {
    let p = previous_content(words, i)?;
    if PREDETERMINERS.contains(&words[p].lower().as_str()) {
        return previous_content(words, p).or(Some(p));
    }
    if words[p].lower() == "of" {
        if let Some(c) = previous_content(words, p)
            .filter(|&c| ["each", "all", "every", "both"].contains(&words[c].lower().as_str()))
        {
            return previous_content(words, c).or(Some(p));
        }
    }
    Some(p)
}

/// The count of the first number word that counts objects before the first work or right
/// after it, also in the phrase a noun for work is of ("the length of all three shelves"; not
/// of marks made in the object without "the": "cut two notches into the beam"), and where it
/// stands.
fn number_count(
    words: &[Word],
    found: &[Mention],
    work: &[Mention],
    nouns: &[String],
) -> Option<(usize, usize)> {
    let first_start = work.first().map_or(words.len(), |m| m.start);
    let second_start = work.get(1).map_or(words.len(), |m| m.start);
    // The first work, each time it is named before the second ("…want photos. Photograph the
    // three crates.").
    let first: Vec<&Mention> = found
        .iter()
        .filter(|m| work.first().is_some_and(|f| f.step == m.step) && m.start < second_start)
        .collect();
    for (i, w) in words.iter().enumerate() {
        let Some(n) = number(w).or_else(|| digits(words, i, work)) else {
            continue;
        };
        let right_after_first_work = first.iter().any(|m| {
            let mut before = before_count(words, i);
            // "how heavy are the two drums?"
            if let Some(b) = before.filter(|&b| is(&words[b], &["is", "are", "was", "were"])) {
                before = previous_content(words, b)
                    .filter(|&a| a == m.end)
                    .or(before);
            }
            before == Some(m.end)
                || (m.noun
                    && before.is_some_and(|b| {
                        words[b].lower() == "of" && previous_content(words, b) == Some(m.end)
                    }))
        });
        let definite = i > 0 && words[i - 1].filler && words[i - 1].clause == w.clause;
        let marks = right_after_first_work
            && !definite
            && next_content(words, i)
                .and_then(|j| next_content(words, j))
                .is_some_and(|k| is(&words[k], INTO) && words.get(k + 1).is_some_and(|w| w.filler));
        if (i < first_start || right_after_first_work) && counts_objects(words, i, nouns) && !marks
        {
            return Some((n, i));
        }
    }
    None
}

/// Whether the "and" at `i` joins two noun phrases of objects ("the gear and the valve", "block
/// A and block B"): not work ("a photo and its weight"), nor the subject of a clause of its own.
fn joins_objects(words: &[Word], i: usize, found: &[Mention]) -> bool {
    let w = &words[i];
    let Some(next) = words.get(i + 1).filter(|n| n.clause == w.clause) else {
        return false;
    };
    let starts_work = |i: usize| found.iter().any(|m| m.start == i);
    // The phrase after "and", to its end: no work in it ("and a new tag scan").
    let conjunct_works = (i + 1..words.len())
        .take_while(|&j| {
            words[j].clause == w.clause
                && !is(&words[j], PREPOSITIONS)
                && (j == i + 1 || !is(&words[j], JOINERS))
        })
        .any(starts_work);
    let after_work_noun =
        previous_content(words, i).is_some_and(|p| found.iter().any(|m| m.noun && m.end == p));
    if conjunct_works || after_work_noun {
        return false;
    }
    // "and then the box": as "and the box".
    if is(next, &["then", "also"]) {
        return joins_objects(words, i + 1, found);
    }
    if DETERMINERS.iter().any(|d| next.stem == stem(d)) && next.filler || next.stem == "another" {
        return next_content(words, i).is_some() && !starts_a_clause(words, i);
    }
    let before: Vec<&str> = (0..i)
        .rev()
        .take_while(|&j| words[j].clause == w.clause)
        .filter(|&j| !words[j].filler)
        .take(3)
        .map(|j| words[j].stem.as_str())
        .collect();
    !next.filler && (before.contains(&next.stem.as_str()) || bare_conjunct(words, i, found))
}

/// Whether a word that could be a noun of a thing: no word the planner knows, no number,
/// colour or work, and not shaped like a verb form or an adverb.
fn thing_like(w: &Word, i: usize, found: &[Mention]) -> bool {
    let lower = w.lower();
    !w.filler
        && !known(w)
        && number(w).is_none()
        && !COLOURS.contains(&lower.as_str())
        && lower.chars().all(char::is_alphabetic)
        && !["ed", "ly"].iter().any(|e| lower.ends_with(e))
        && !found.iter().any(|m| (m.start..=m.end).contains(&i))
}

/// "the flour and sugar bags", "the salt and pepper shaker": two nouns before one they may
/// share, which names one thing or two (`nouns` are the nouns of work).
fn shares_a_noun(words: &[Word], i: usize, found: &[Mention], nouns: &[String]) -> bool {
    let same = |j: usize| words.get(j).filter(|n| n.clause == words[i].clause);
    // Nouns of work name what is worked on, not things ("the barcode and serial number").
    let thing =
        |j: usize| same(j).is_some_and(|w| thing_like(w, j, found) && !nouns.contains(&w.stem));
    i > 0
        && thing(i - 1)
        && thing(i + 1)
        && same(i + 2).is_some_and(|_| thing_like(&words[i + 2], i + 2, found))
        && crate::roles::determiner_before(words, i - 1).is_some()
}

/// "the hammer and chisel", "weigh crate and pallet": a bare noun after "and" that ends its noun
/// phrase (the clause ends, or a joiner, a preposition or "together" follows; not "label it",
/// a verb with its object), after a noun that ends the noun phrase a determiner or a verb of
/// work opens.
fn bare_conjunct(words: &[Word], i: usize, found: &[Mention]) -> bool {
    let same = |j: usize| words.get(j).filter(|n| n.clause == words[i].clause);
    if i == 0 || same(i - 1).is_none() || !thing_like(&words[i + 1], i + 1, found) {
        return false;
    }
    // A label may follow either noun ("crate 3 and bin 4", "block A and tray B").
    let label = |j: usize| {
        same(j).is_some_and(|n| {
            n.raw.chars().all(|c| c.is_ascii_digit()) || (n.raw.len() == 1 && n.is_name(false))
        })
    };
    let after = if label(i + 2) { i + 3 } else { i + 2 };
    // Not "of": "the frame and legs of the chair" are parts of one object.
    let ends = same(after).is_none_or(|n| {
        (is(n, JOINERS) || is(n, PREPOSITIONS) || is(n, &["together", "please", "now"]))
            && n.lower() != "of"
            || COLOURS.contains(&n.lower().as_str())
    });
    let mut j = if label(i - 1) && i >= 2 { i - 2 } else { i - 1 };
    if !ends || !thing_like(&words[j], j, found) {
        return false;
    }
    for _ in 0..3 {
        if j == 0 || same(j - 1).is_none() {
            return false;
        }
        j -= 1;
        let w = &words[j];
        if (w.filler && w.lower() != "it") || found.iter().any(|m| m.end == j && !m.noun) {
            return true;
        }
        if !thing_like(w, j, found) {
            return false;
        }
    }
    false
}

/// Items of a list before the clause at `clause` that begins with a determiner ("take the
/// hammer, the chisel and the saw blade"): each earlier clause of the sentence that is a bare
/// noun phrase, and the noun phrase that ends the clause before them.
fn listed_before(words: &[Word], clause: usize, found: &[Mention]) -> usize {
    let in_clause =
        |c: usize| -> Vec<usize> { (0..words.len()).filter(|&j| words[j].clause == c).collect() };
    let opens_with_determiner = |c: usize| {
        in_clause(c)
            .first()
            .is_some_and(|&j| words[j].filler && words[j].lower() != "it")
    };
    let works = |c: usize| found.iter().any(|m| words[m.start].clause == c);
    if !opens_with_determiner(clause) {
        return 0;
    }
    let sentence = in_clause(clause).first().map(|&j| words[j].sentence);
    let mut items = 0;
    let mut c = clause;
    while c > 0 {
        c -= 1;
        let ws = in_clause(c);
        let Some(&last) = ws.last() else {
            return items;
        };
        if Some(words[last].sentence) != sentence {
            return items;
        }
        let ends_noun_phrase = crate::roles::determiner_before(words, last).is_some()
            && !found.iter().any(|m| m.end == last);
        if opens_with_determiner(c) && !works(c) {
            items += 1;
            continue;
        }
        return items + usize::from(ends_noun_phrase);
    }
    items
}

/// How the work's sentence refers to objects named in a sentence of context before it.
fn refers_to_many(words: &[Word], sentence: usize) -> Option<bool> {
    let ws = || words.iter().filter(|w| w.sentence == sentence);
    let plural = [
        "them", "they", "these", "those", "their", "all", "both", "each",
    ];
    if ws().any(|w| plural.contains(&w.lower().as_str())) {
        return Some(true);
    }
    let singular = ["it", "its", "one", "this", "that"];
    ws().any(|w| singular.contains(&w.lower().as_str()))
        .then_some(false)
}

/// How many objects the text names (see the crate documentation); `found` are all mentions of
/// work, `work` the steps they make, `nouns` the words that name work as nouns. Objects named only in a
/// sentence of context before the work count when the work refers to them as many ("them"),
/// not when as one ("it"); otherwise which are meant is unclear, and that is the error.
pub(crate) fn objects(
    words: &[Word],
    found: &[Mention],
    work: &[Mention],
    nouns: &[String],
) -> Result<usize, String> {
    let second_start = work.get(1).map_or(words.len(), |m| m.start);
    let work_sentence = work.first().map(|m| words[m.start].sentence);
    let mut sources: Vec<(usize, usize)> = Vec::new();
    if let Some((n, i)) = number_count(words, found, work, nouns) {
        sources.push((n - 1, i));
    }
    for i in 0..second_start.min(words.len()) {
        if words[i].stem == "and" && shares_a_noun(words, i, found, nouns) {
            return Err(format!(
                "\"{} and {} {}\" may name one thing or two",
                words[i - 1].raw,
                words[i + 1].raw,
                words[i + 2].raw
            ));
        }
        if words[i].stem == "and" && joins_objects(words, i, found) {
            let listed = listed_before(words, words[i].clause, found);
            sources.push((1 + listed, i));
        }
    }
    let (mut count, mut context) = (1, 0);
    for (extra, i) in sources {
        if work_sentence.is_some_and(|s| words[i].sentence < s) {
            context += extra;
        } else {
            count += extra;
        }
    }
    if context == 0 {
        return Ok(count);
    }
    match work_sentence.and_then(|s| refers_to_many(words, s)) {
        Some(true) => Ok(count + context),
        Some(false) => Ok(count),
        None => Err(
            "objects are named before the work, and the work does not say which of them it is for"
                .into(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use crate::check_short as check;

    #[test]
    fn numbers_of_work_units_places_and_hyphenated_numbers_count_no_objects() {
        check(&[
            ("Give the bench three coats of enamel.", "F Paint"),
            ("Snap four pictures of the kiln.", "F Photograph"),
            ("Weigh the two-gallon bucket.", "F Measure"),
            ("Trim six inches off the hose.", "F Cut"),
            ("Measure the slab at three spots.", "F Measure"),
            ("Two weeks ago the crate arrived. Scan it.", "F ScanQR"),
            ("Photograph one of the two vases.", "F Photograph"),
        ]);
    }

    #[test]
    fn numbers_and_lists_of_objects_count_them() {
        check(&[
            ("Weigh two of the sacks.", "F F Measure"),
            (
                "Photograph the three jugs on the shelf.",
                "F F F Photograph",
            ),
            (
                "Take the kettle, the ladle and the pot, then weigh them.",
                "F F F Measure",
            ),
            (
                "Weigh the pot and then a quick photo.",
                "F Measure Photograph",
            ),
            ("Weigh the pot and a new tag scan.", "F Measure ScanQR"),
            ("Scan all three pallets.", "F F F ScanQR"),
            ("Photograph those 3 kettles.", "F F F Photograph"),
            ("weigh 3 sacks then scan em", "F F F Measure ScanQR"),
            ("Paint all of the four chairs.", "F F F F Paint"),
            ("A picture of the two jugs, please.", "F F Photograph"),
            ("How long are the three poles?", "F F F Measure"),
            (
                "The buyer wants pictures. Photograph the two urns.",
                "F F Photograph",
            ),
        ]);
    }

    #[test]
    fn digits_that_label_measure_or_time_count_nothing() {
        check(&[
            ("Weigh crate 3 and bin 4 at 10 am.", "F F Measure"),
            ("Scan the 12 o'clock delivery.", "F ScanQR"),
            ("Cut 15 mm off the 40 cm rod.", "F Cut"),
        ]);
    }

    #[test]
    fn a_bare_noun_after_and_is_an_object_where_it_ends_the_phrase() {
        check(&[
            ("Weigh the saucer and cup together.", "F F Measure"),
            ("scan box and tray then pic", "F F ScanQR Photograph"),
            ("Paint the crate red and blue.", "F Paint"),
            ("Weigh the tub and then the pail.", "F F Measure"),
            ("Glue the casing and fitting together.", "F F Join"),
            ("Paint the bench and stool white.", "F F Paint"),
            ("Paint the lid and base of the urn.", "F Paint"),
            ("Weigh the rice and bean sacks.", "Unclear"),
            ("The van brought 3 drums. Scan them.", "F F F ScanQR"),
            ("Weigh the kettle and label it.", "Unsupported \"label\""),
        ]);
    }

    #[test]
    fn objects_named_before_the_work_count_as_the_work_refers_to_them() {
        check(&[
            ("The crate and the drum came in. Weigh them.", "F F Measure"),
            ("The crate and the drum came in. Weigh it.", "F Measure"),
            ("The crate and the drum came in. Weigh the drum.", "Unclear"),
        ]);
    }
}
