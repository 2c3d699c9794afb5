//! The intent as words: stems, clauses and sentences, and the small word lists the planner reads
//! English with.

/// Verbs that ask for the object to be carried somewhere (as stems of [`stem`]).
pub const DELIVERY_VERBS: &[&str] = &[
    "move",
    "bring",
    "take",
    "place",
    "put",
    "leave",
    "send",
    "carry",
    "transfer",
    "drop",
    "set",
    "hand",
    "haul",
    "ship",
    "shift",
    "relocate",
    "deliver",
    "store",
    "stow",
    "return",
    "transport",
    "convey",
    "dispatch",
];
/// Delivery verbs that need no place word after them.
pub(crate) const DELIVERY_ALONE: &[&str] = &["deliver", "store", "stow", "return"];
/// Words after a delivery verb that name where to.
pub(crate) const PLACE_WORDS: &[&str] = &[
    "to", "into", "in", "on", "onto", "at", "back", "inside", "off",
];
/// Words skipped when matching phrases.
const FILLERS: &[&str] = &[
    "the", "a", "an", "its", "it", "their", "them", "this", "these", "those", "his", "her", "our",
    "my", "your", "s", "t",
];
/// Prepositions: what follows is what the work is done to or by ("a photo of its tag").
pub(crate) const PREPOSITIONS: &[&str] = &[
    "of", "to", "by", "in", "into", "on", "onto", "at", "for", "with", "from",
];
/// Forms of "to be" and modals that show a noun phrase is the subject of a new clause.
pub(crate) const AUXILIARIES: &[&str] = &[
    "is", "are", "was", "were", "be", "been", "should", "must", "can", "will", "has", "have",
    "needs", "gets",
];
pub(crate) const DETERMINERS: &[&str] = &["the", "a", "an", "another"];
pub(crate) const NEGATIONS: &[&str] = &[
    "not", "don", "dont", "never", "without", "no", "doesn", "didn", "shouldn", "mustn", "won",
    "wouldn", "couldn", "isn", "aren", "wasn", "weren", "cannot", "needn", "nobody", "nothing",
    "neither", "nor",
];
/// The number words from two to ten, with their numbers.
pub const CARDINALS: &[(&str, usize)] = &[
    ("two", 2),
    ("three", 3),
    ("four", 4),
    ("five", 5),
    ("six", 6),
    ("seven", 7),
    ("eight", 8),
    ("nine", 9),
    ("ten", 10),
];
/// Words other than the cardinals that count objects.
const COUNTING_WORDS: &[(&str, usize)] = &[("both", 2), ("pair", 2), ("couple", 2)];
/// Words after a number that name pieces of one object, or no objects at all.
#[rustfmt::skip]
pub(crate) const NOT_OBJECTS: &[&str] = &[
    // pieces of one object, places on it
    "halves", "sides", "ends", "thirds", "quarters", "points", "spots", "places", "locations",
    "positions", "angles", "corners", "edges", "layers", "coats", "times", "and", "or",
    // units of length, weight, heat, time and amount
    "cm", "mm", "m", "km", "centimetres", "centimeters", "millimetres", "millimeters", "metres",
    "meters", "inches", "inch", "feet", "foot", "yards", "kg", "g", "kilos", "kilograms",
    "grams", "pounds", "lbs", "tons", "tonnes", "litres", "liters", "ml", "gallons", "degrees",
    "percent", "seconds", "minutes", "hours", "days", "weeks", "months", "years", "o",
];
/// Words that start a clause whose work comes before the other clause's ("prior to").
pub(crate) const BEFORE: &[&str] = &["before", "prior"];
/// "Y after X": X is done first.
pub(crate) const AFTER: &[&str] = &["after", "once", "until", "when"];
/// Words that end one part of a clause and start another.
pub(crate) const JOINERS: &[&str] = &["and", "then", "or", "but", "plus", "so", "afterward"];
/// Words after which a number counts marks made in the object, not objects ("cut two notches
/// into the beam").
pub(crate) const INTO: &[&str] = &["into", "onto", "on", "along", "across", "through", "around"];
/// "How heavy is it?": what an adjective after "how" asks for, as a word of the catalog's phrases.
pub(crate) const HOW: &[(&str, &str)] = &[
    ("heavy", "weight"),
    ("long", "length"),
    ("wide", "width"),
    ("tall", "height"),
    ("high", "height"),
    ("thick", "thickness"),
    ("hot", "temperature"),
    ("warm", "temperature"),
    ("cold", "temperature"),
    ("big", "size"),
    ("large", "size"),
];
/// Words that may stand where a verb does but ask for no action on the object: English's
/// function words (there is no dictionary to tell them from verbs), words of courtesy and time,
/// and verbs of asking, handing over and carrying, which the fetches and a delivery already do.
/// A word at a verb's place that is none of these and names no skill asks for an action the fleet
/// does not have ([`crate::NoPlan::Unsupported`]).
#[rustfmt::skip]
pub(crate) const KNOWN: &[&str] = &[
    // courtesy, time, order
    "please", "kindly", "now", "also", "just", "then", "next", "first", "firstly", "second",
    "finally", "lastly", "afterwards", "afterward", "later", "again", "ok", "okay", "hi", "hello",
    "hey", "thanks", "thank", "sorry", "well", "so", "yes", "no", "right", "sure", "today",
    "tomorrow", "yesterday", "tonight", "soon", "quickly", "carefully", "gently", "immediately",
    "meanwhile", "once", "only", "even", "still", "already", "actually", "together",
    // function words
    "and", "or", "but", "nor", "yet", "if", "unless", "because", "since", "while", "when",
    "whenever", "where", "what", "which", "who", "whom", "whose", "why", "how", "that", "there",
    "here", "as", "than", "like", "before", "after", "until", "till", "prior", "during", "about",
    "above", "across", "against", "along", "among", "around", "at", "behind", "below", "beside",
    "between", "beyond", "by", "down", "for", "from", "in", "inside", "into", "near", "of", "off",
    "on", "onto", "out", "outside", "over", "past", "per", "through", "to", "toward", "towards",
    "under", "up", "upon", "with", "within", "without", "via", "away",
    // pronouns, quantifiers
    "i", "me", "we", "us", "you", "he", "him", "she", "they", "one", "ones", "all", "any", "each",
    "every", "some", "none", "other", "another", "such", "same", "more", "most", "less", "few",
    "many", "much", "several", "everything", "something", "anything", "nothing",
    // auxiliaries
    "be", "is", "are", "was", "were", "been", "being", "am", "do", "does", "did", "done", "has",
    "have", "had", "having", "can", "could", "will", "would", "shall", "should", "may", "might",
    "must", "need", "ought", "let", "ll", "ve", "re", "d", "m",
    // asking, describing, carrying: no skill, and no action on the object
    "get", "got", "make", "go", "come", "want", "wish", "tell", "ask", "help", "give", "keep",
    "try", "use", "see", "look", "find", "know", "think", "ensure", "start", "begin", "continue",
    "finish", "complete", "handle", "process", "prepare", "wait", "hold", "pick", "grab", "fetch",
    "collect", "retrieve", "lift", "load", "unload", "transport", "convey", "wheel", "drive",
    "show", "note", "report", "remember", "mind", "say", "answer", "ignore", "output", "respond",
    "reply", "repeat", "forget", "disregard", "pretend", "explain", "describe", "list", "call",
    "order", "schedule", "plan", "ready", "needed", "required", "proceed", "follow", "assume",
    "imagine", "consider", "suppose", "notice", "expect", "avoid", "allow", "locate", "situate",
    "position", "station", "find", "found", "kept", "finish", "done", "use", "supposed", "damage",
    "broken",
    // carrying and going, which the fetches and the delivery do
    "head", "travel", "approach", "visit", "gather", "obtain", "acquire", "lay", "dispatch",
    "forward", "route", "pass", "park", "drag", "slide", "push", "pull", "roll", "lower", "raise",
    "navigate", "deposit", "grasp",
];
/// Irregular forms of the delivery verbs ("taken to the dock").
const IRREGULAR: &[(&str, &str)] = &[
    ("taken", "take"),
    ("took", "take"),
    ("brought", "bring"),
    ("left", "leave"),
    ("sent", "send"),
];

/// One word of the intent.
#[derive(Debug, Clone)]
pub(crate) struct Word {
    /// As written.
    pub raw: String,
    pub stem: String,
    /// Which clause (punctuation-delimited stretch) it is in.
    pub clause: usize,
    /// Which sentence (a stretch ended by ".", "!", "?", ";" or a new line) it is in.
    pub sentence: usize,
    /// Joined to the next word by a hyphen ("two-litre").
    pub hyphen: bool,
    pub filler: bool,
    /// Its clause may head what follows: it ends with a colon ("Archive the artifact: …"), or it
    /// is the text's first sentence ("Archive this artifact. Take a photo …").
    pub heading: bool,
    /// Its sentence ends with "?".
    pub question: bool,
}

impl Word {
    fn new(raw: String, clause: usize, sentence: usize, hyphen: bool) -> Word {
        let lower = raw.to_lowercase();
        Word {
            filler: FILLERS.contains(&lower.as_str()),
            stem: stem(&lower),
            raw,
            clause,
            sentence,
            hyphen,
            heading: false,
            question: false,
        }
    }

    pub fn lower(&self) -> String {
        self.raw.to_lowercase()
    }

    /// A word of the text's own (a name or a label such as "Zone A"): capitalised, not at the
    /// start of its clause.
    pub fn is_name(&self, first_of_clause: bool) -> bool {
        !first_of_clause && self.raw.chars().next().is_some_and(char::is_uppercase)
    }
}

/// A crude English stem: plural, past and progressive endings and a final "e" removed, a doubled
/// final consonant undoubled ("scanned" → "scan", "glues" → "glu", "boxes" → "box").
pub fn stem(word: &str) -> String {
    let mut w = word.to_lowercase();
    if let Some((_, base)) = IRREGULAR.iter().find(|(form, _)| *form == w) {
        return stem(base);
    }
    let undouble = |w: &mut String| {
        let b = w.as_bytes();
        let n = b.len();
        if n >= 3 && b[n - 1] == b[n - 2] && b"bdgmnprt".contains(&b[n - 1]) {
            w.pop();
        }
    };
    if w.len() > 4 && w.ends_with("ing") {
        w.truncate(w.len() - 3);
        undouble(&mut w);
    } else if w.len() > 4 && (w.ends_with("ied") || w.ends_with("ies")) {
        w.truncate(w.len() - 3);
        w.push('y');
    } else if w.len() > 3 && w.ends_with("ed") {
        w.truncate(w.len() - 2);
        undouble(&mut w);
    } else if w.len() > 3 && w.ends_with("es") && {
        let base = &w[..w.len() - 2];
        ["s", "x", "z", "ch", "sh"]
            .iter()
            .any(|e| base.ends_with(e))
    } {
        w.truncate(w.len() - 2);
    } else if w.len() > 3 && w.ends_with('s') && !w.ends_with("ss") {
        w.pop();
    }
    if w.len() > 6 && w.ends_with("ment") {
        w.truncate(w.len() - 4);
    }
    if w.len() > 3 && w.ends_with('e') {
        w.pop();
    }
    w
}

/// The intent's words, with their clauses and sentences.
pub(crate) fn words(text: &str) -> Vec<Word> {
    let mut out: Vec<Word> = Vec::new();
    let (mut clause, mut sentence) = (0, 0);
    let mut current = String::new();
    let chars: Vec<char> = text.chars().collect();
    for (k, &c) in chars.iter().enumerate() {
        if c.is_alphanumeric() {
            current.push(c);
            continue;
        }
        if !current.is_empty() {
            let hyphen = c == '-' && chars.get(k + 1).is_some_and(|n| n.is_alphanumeric());
            out.push(Word::new(
                std::mem::take(&mut current),
                clause,
                sentence,
                hyphen,
            ));
        }
        if c == ':' || (clause == 0 && matches!(c, '.' | '!')) {
            for w in out.iter_mut().rev().take_while(|w| w.clause == clause) {
                w.heading = true;
            }
        }
        if matches!(c, '.' | ',' | ';' | ':' | '!' | '?' | '\n' | '(' | ')') {
            clause += 1;
        }
        if c == '?' {
            for w in out.iter_mut().rev().take_while(|w| w.sentence == sentence) {
                w.question = true;
            }
        }
        if matches!(c, '.' | ';' | '!' | '?' | '\n') {
            sentence += 1;
        }
    }
    if !current.is_empty() {
        out.push(Word::new(current, clause, sentence, false));
    }
    out
}

/// The non-filler word before `i` in the same clause.
pub(crate) fn previous_content(words: &[Word], i: usize) -> Option<usize> {
    (0..i)
        .rev()
        .take_while(|&j| words[j].clause == words[i].clause)
        .find(|&j| !words[j].filler)
}

pub(crate) fn next_content(words: &[Word], i: usize) -> Option<usize> {
    (i + 1..words.len())
        .take_while(|&j| words[j].clause == words[i].clause)
        .find(|&j| !words[j].filler)
}

pub(crate) fn is(word: &Word, stems: &[&str]) -> bool {
    stems.iter().any(|s| stem(s) == word.stem)
}

pub(crate) fn first_of_clause(words: &[Word], i: usize) -> bool {
    i == 0 || words[i - 1].clause != words[i].clause
}

/// A number word's count, if `word` is one.
pub(crate) fn number(word: &Word) -> Option<usize> {
    CARDINALS
        .iter()
        .chain(COUNTING_WORDS)
        .find(|(n, _)| word.stem == stem(n))
        .map(|(_, n)| *n)
}

/// Whether `word` looks like a past participle ("sanded", "taken").
pub(crate) fn participle(word: &Word) -> bool {
    let lower = word.lower();
    (lower.len() > 4 && lower.ends_with("ed"))
        || IRREGULAR
            .iter()
            .any(|(form, _)| *form == lower && *form != "took")
}

/// Whether `word` is a word the planner knows to ask for no action ([`KNOWN`], the delivery
/// verbs, fillers, negations, numbers, place words).
pub(crate) fn known(word: &Word) -> bool {
    word.filler
        || is(word, KNOWN)
        || is(word, DELIVERY_VERBS)
        || is(word, NEGATIONS)
        || is(word, PLACE_WORDS)
        || number(word).is_some()
        || KNOWN.contains(&word.lower().as_str())
}
