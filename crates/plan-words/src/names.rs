//! A skill's name read as English: `ScanQR` is the verb "scan" and the words "QR" after it,
//! `check_temperature` the verb "check" and "temperature". The name is all there is to read (a
//! catalog's descriptions are sentences of their own and its phrases list nouns beside verbs),
//! so a name that does not start with something shaped like a verb is said as it is.

/// How a skill reads in a clause.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Action {
    /// The verb in the third person ("scans") and the words of the name after it ("QR"; empty
    /// when the name is the verb alone).
    Verb { verb: String, rest: String },
    /// A name that starts with no verb ("QualityCheck", "QRScan"), said as the catalog spells it.
    Name(String),
}

/// Endings of English nouns that a verb does not have: a name starting with such a word
/// ("Welding", "Inspection") names the work rather than doing it.
const NOUN_ENDINGS: [&str; 5] = ["ing", "ion", "ment", "ness", "ity"];

/// How `name` reads. `phrases` are the skill's words of the catalog: a first word that is one of
/// them is a verb whatever its ending ("Position" with the phrase "position").
pub(crate) fn action(name: &str, phrases: &[String]) -> Action {
    let words = words(name);
    let Some((first, rest)) = words.split_first() else {
        return Action::Name(name.to_string());
    };
    let lower = first.to_lowercase();
    let named = phrases
        .iter()
        .any(|p| p.trim().eq_ignore_ascii_case(&lower));
    let shaped = first.chars().count() >= 2
        && first.chars().all(char::is_alphabetic)
        && !is_acronym(first)
        && !NOUN_ENDINGS.iter().any(|e| lower.ends_with(e));
    if !(named || shaped) {
        return Action::Name(name.to_string());
    }
    let rest: Vec<String> = rest.iter().map(|w| spoken(w)).collect();
    Action::Verb {
        verb: third_person(&lower),
        rest: rest.join(" "),
    }
}

/// The words of a name: split at `_`, `-` and other non-alphanumerics, where a lower-case
/// letter meets an upper-case one ("ScanQR" → "Scan", "QR"), where an acronym meets the next
/// word ("QRScan" → "QR", "Scan") and where letters meet digits.
fn words(name: &str) -> Vec<String> {
    let chars: Vec<char> = name.chars().collect();
    let mut words = Vec::new();
    let mut word = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if !c.is_alphanumeric() {
            push_word(&mut words, &mut word);
            continue;
        }
        if let Some(&before) = i.checked_sub(1).and_then(|b| chars.get(b)) {
            let after = chars.get(i + 1).copied();
            let camel = before.is_lowercase() && c.is_uppercase();
            let acronym_ends =
                before.is_uppercase() && c.is_uppercase() && after.is_some_and(char::is_lowercase);
            let digits = before.is_numeric() != c.is_numeric() && before.is_alphanumeric();
            if camel || acronym_ends || digits {
                push_word(&mut words, &mut word);
            }
        }
        word.push(c);
    }
    push_word(&mut words, &mut word);
    words
}

fn push_word(words: &mut Vec<String>, word: &mut String) {
    if !word.is_empty() {
        words.push(std::mem::take(word));
    }
}

/// Two or more letters, all upper case ("QR", "ID").
fn is_acronym(word: &str) -> bool {
    word.chars().count() >= 2 && word.chars().all(|c| c.is_uppercase())
}

/// A word as a sentence says it: acronyms as they are, every other word in lower case.
fn spoken(word: &str) -> String {
    if is_acronym(word) {
        word.to_string()
    } else {
        word.to_lowercase()
    }
}

/// The third person singular of a verb in lower case: "cut" → "cuts", "push" → "pushes",
/// "verify" → "verifies", "spray" → "sprays".
fn third_person(verb: &str) -> String {
    if ["s", "x", "z", "ch", "sh", "o"]
        .iter()
        .any(|e| verb.ends_with(e))
    {
        return format!("{verb}es");
    }
    if let Some(stem) = verb.strip_suffix('y') {
        if stem.chars().last().is_some_and(|c| !"aeiou".contains(c)) {
            return format!("{stem}ies");
        }
    }
    format!("{verb}s")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn verb(verb: &str, rest: &str) -> Action {
        Action::Verb {
            verb: verb.into(),
            rest: rest.into(),
        }
    }

    #[test]
    fn the_papers_skills_read_as_verbs() {
        let cases = [
            ("Navigate", "navigates"),
            ("Grasp", "grasps"),
            ("Deposit", "deposits"),
            ("Join", "joins"),
            ("Cut", "cuts"),
            ("Paint", "paints"),
            ("Measure", "measures"),
            ("Photograph", "photographs"),
        ];
        for (name, said) in cases {
            assert_eq!(action(name, &[]), verb(said, ""), "{name}");
        }
        assert_eq!(action("ScanQR", &[]), verb("scans", "QR"));
    }

    #[test]
    fn names_split_into_words_at_case_separators_and_digits() {
        assert_eq!(words("ScanQR"), ["Scan", "QR"]);
        assert_eq!(words("QRScan"), ["QR", "Scan"]);
        assert_eq!(words("check_temperature"), ["check", "temperature"]);
        assert_eq!(words("pick-up2"), ["pick", "up", "2"]);
        assert_eq!(words("--"), Vec::<String>::new());
        assert_eq!(
            action("CheckTemperature", &[]),
            verb("checks", "temperature")
        );
    }

    #[test]
    fn verbs_take_the_ending_english_gives_them() {
        assert_eq!(third_person("push"), "pushes");
        assert_eq!(third_person("fix"), "fixes");
        assert_eq!(third_person("go"), "goes");
        assert_eq!(third_person("fly"), "flies");
        assert_eq!(third_person("verify"), "verifies");
        assert_eq!(third_person("spray"), "sprays");
    }

    #[test]
    fn a_name_that_starts_with_no_verb_is_said_as_it_is() {
        for name in ["QRScan", "Welding", "Inspection", "X", "3D", "_"] {
            assert_eq!(action(name, &[]), Action::Name(name.into()), "{name}");
        }
        assert_eq!(
            action("Position", &["position".into()]),
            verb("positions", "")
        );
    }
}
