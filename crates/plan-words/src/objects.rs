//! What the clauses call the objects of a plan. A plan names no objects, so they are counted as
//! the paper's conventions make plans (`benchmarks/intents/README.md`): each leg that goes to
//! pick something up before the first work fetches one object (and the first pick-up does in
//! any case). One object is "the object" (or its given name) once and "it" after; several are
//! "the first object", "the second object"… (or their names) until the first work, and "them"
//! from then on, since the work is done on all of them ("Vulcan joins them").

/// A noun phrase for the objects, and whether it is plural.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Noun {
    pub text: String,
    pub plural: bool,
    /// `text` is a pronoun ("it", "them"), not a name.
    pub is_pronoun: bool,
}

impl Noun {
    fn named(text: String) -> Noun {
        Noun {
            text,
            plural: false,
            is_pronoun: false,
        }
    }

    /// The pronoun for this noun once said: "it" or "them".
    pub fn pronoun(&self) -> &'static str {
        if self.plural {
            "them"
        } else {
            "it"
        }
    }

    /// "its X", "their X", or "the X of the casing".
    pub fn possessive(&self, thing: &str) -> String {
        match (self.is_pronoun, self.plural) {
            (true, true) => format!("their {thing}"),
            (true, false) => format!("its {thing}"),
            (false, _) => format!("the {thing} of {}", self.text),
        }
    }
}

/// The objects of one plan as its clauses mention them, in order.
pub(crate) struct Objects<'n> {
    names: &'n [&'n str],
    /// How many the plan fetches (at least one).
    count: usize,
    introduced: usize,
    worked_on: bool,
}

const ORDINALS: [&str; 10] = [
    "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth",
];

/// "first" … "tenth", then "11th", "21st", "22nd"…
fn ordinal(n: usize) -> String {
    if let Some(word) = n.checked_sub(1).and_then(|i| ORDINALS.get(i)) {
        return word.to_string();
    }
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

impl<'n> Objects<'n> {
    /// `count` objects (at least one is assumed), the first ones called `names`.
    pub fn new(count: usize, names: &'n [&'n str]) -> Objects<'n> {
        Objects {
            names,
            count: count.max(1),
            introduced: 0,
            worked_on: false,
        }
    }

    /// The next object, by its name: the first time it is mentioned.
    pub fn introduce(&mut self) -> Noun {
        self.introduced += 1;
        self.name_of(self.introduced)
    }

    /// The objects as the next clause mentions them (introducing the first if none was).
    pub fn mention(&mut self) -> Noun {
        match (self.introduced, self.count, self.worked_on) {
            (0, _, _) => self.introduce(),
            (_, 1, _) => Noun {
                text: "it".into(),
                plural: false,
                is_pronoun: true,
            },
            (_, _, true) => Noun {
                text: "them".into(),
                plural: true,
                is_pronoun: true,
            },
            // One of several, before the work: the one the plan handled last.
            (n, _, false) => self.name_of(n),
        }
    }

    /// Work is being done: from now on several objects are one lot.
    pub fn worked_on(&mut self) {
        self.worked_on = true;
    }

    /// Object `n` (from 1): its given name, or "the object" / "the n-th object".
    fn name_of(&self, n: usize) -> Noun {
        let text = match self.names.get(n - 1) {
            Some(name) if !name.trim().is_empty() => name.trim().to_string(),
            _ if self.count == 1 => "the object".to_string(),
            _ => format!("the {} object", ordinal(n)),
        };
        Noun::named(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_object_is_named_once_then_it() {
        let mut objects = Objects::new(1, &[]);
        assert_eq!(objects.mention().text, "the object");
        assert_eq!(objects.mention().text, "it");
        let mut casing = Objects::new(0, &["the casing"]);
        assert_eq!(casing.introduce().text, "the casing");
        assert_eq!(casing.mention().possessive("QR"), "its QR");
    }

    #[test]
    fn several_objects_are_counted_until_worked_on_then_them() {
        let mut objects = Objects::new(3, &["the gear"]);
        assert_eq!(objects.introduce().text, "the gear");
        assert_eq!(objects.introduce().text, "the second object");
        assert_eq!(objects.mention().text, "the second object");
        objects.worked_on();
        let them = objects.mention();
        assert_eq!((them.text.as_str(), them.pronoun()), ("them", "them"));
        assert_eq!(them.possessive("QR"), "their QR");
    }

    #[test]
    fn ordinals_go_on_past_ten() {
        let said: Vec<String> = [1, 10, 11, 12, 13, 21, 22, 23, 111].map(ordinal).into();
        assert_eq!(
            said,
            ["first", "tenth", "11th", "12th", "13th", "21st", "22nd", "23rd", "111th"]
        );
    }
}
