//! Hurried notes: operators write "pls weigh crate 4 n pic asap" or "qr + wt on the tote". Before
//! the intent is read, the shorthand it is written in is spelled out, word for word, so that every
//! later rule reads plain English: each abbreviation of [`SHORTHAND`] (as a whole word, in any
//! case; not a capital letter alone, a label such as "Gate N", nor joined to another word by a
//! hyphen, an apostrophe or a slash, "U-bolt") becomes its word, and "+" or "&" becomes "and".
//! Nothing else changes: an
//! abbreviation stands for one word and the planner never guesses one (a word that is no entry
//! stays as written, and may still be a typo of a catalog word, see `typos`).

/// Abbreviations of hurried notes and the words they stand for. Only the words spelled out here
/// are read as abbreviations; each is either a word the planner knows to ask for no action, or a
/// word of the catalog's phrases.
const SHORTHAND: &[(&str, &str)] = &[
    ("pls", "please"),
    ("plz", "please"),
    ("plse", "please"),
    ("thx", "thanks"),
    ("thnx", "thanks"),
    ("ty", "thanks"),
    ("asap", "now"),
    ("n", "and"),
    ("em", "them"),
    ("u", "you"),
    ("b4", "before"),
    ("thru", "through"),
    ("pic", "picture"),
    ("pics", "pictures"),
    ("pix", "pictures"),
    ("wt", "weight"),
    ("wgt", "weight"),
    ("temp", "temperature"),
    ("dims", "dimensions"),
    ("msmt", "measurement"),
];

/// The word `abbreviation` stands for, with its first letter's case.
fn spelled(abbreviation: &str) -> Option<String> {
    let lower = abbreviation.to_lowercase();
    let (_, word) = SHORTHAND.iter().find(|(a, _)| *a == lower)?;
    let capital = abbreviation.chars().next().is_some_and(char::is_uppercase);
    if capital && lower.chars().count() == 1 {
        return None;
    }
    Some(if capital {
        let mut chars = word.chars();
        chars
            .next()
            .map(|c| c.to_uppercase().chain(chars).collect())
            .unwrap_or_default()
    } else {
        (*word).to_string()
    })
}

/// `text` with its shorthand spelled out (see the module documentation).
pub(crate) fn spell_out(text: &str) -> String {
    const JOINED: &[char] = &['-', '\'', '’', '/'];
    let mut out = String::with_capacity(text.len());
    let mut word = String::new();
    let mut before = ' ';
    let flush = |word: &mut String, out: &mut String, before: char, after: char| {
        let joined = JOINED.contains(&before) || JOINED.contains(&after);
        let spelled = spelled(word).filter(|_| !joined);
        out.push_str(spelled.as_deref().unwrap_or(word));
        word.clear();
    };
    for c in text.chars() {
        if c.is_alphanumeric() {
            word.push(c);
            continue;
        }
        if !word.is_empty() {
            flush(&mut word, &mut out, before, c);
        }
        before = c;
        if c == '+' || c == '&' {
            out.push_str(" and ");
        } else {
            out.push(c);
        }
    }
    flush(&mut word, &mut out, before, ' ');
    out
}

#[cfg(test)]
mod tests {
    use super::spell_out;
    use crate::check_short as check;

    #[test]
    fn abbreviations_and_symbols_are_spelled_out_as_whole_words() {
        assert_eq!(
            spell_out("Pls wt + pic of tote 3 & temp n dims, thx"),
            "Please weight  and  picture of tote 3  and  temperature and dimensions, thanks"
        );
        // Inside a word, or a word of its own that is no entry: unchanged.
        assert_eq!(
            spell_out("picnic in the n-th temple, U-bolt at Gate N"),
            "picnic in the n-th temple, U-bolt at Gate N"
        );
        assert_eq!(spell_out("pickle the wtf"), "pickle the wtf");
    }

    #[test]
    fn a_hurried_note_is_read_as_its_plain_english() {
        check(&[
            ("saw the post n pic it asap", "F Cut T Photograph"),
            ("glue sign, pic after, ty", "F Join T Photograph"),
            ("pls sand the post n pic it", "Unsupported \"sand\""),
        ]);
    }
}
