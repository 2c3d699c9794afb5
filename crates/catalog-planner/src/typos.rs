//! Typos: a word that is no word of the catalog nor one the planner knows, but is a slip of the
//! finger away from a catalog phrase's word or a delivery verb, is read as that word. Distances
//! are counted by edits (insertion, deletion, swap of neighbours, substitution of neighbouring
//! keys), on the word as written and on its stem ("wled" is "weld", though its stem is "wl"). A
//! doubled letter is one edit even against a word of 3 letters ("cutt", "scann"). Where the
//! nearest words belong to different skills the word is left as written, since the planner does
//! not guess which was meant.

use crate::words::{first_of_clause, known, Word};

/// A word a typo may be of, and which skill (or the delivery verbs) it names.
#[derive(Debug, Clone)]
pub(crate) struct Target {
    /// The word as compared: a stem of the catalog, or a word of it as written ("measure").
    pub form: String,
    /// The stem a typo of it takes.
    pub stem: String,
    /// The same number for the words of one skill.
    pub group: usize,
}

/// Whether two keys are neighbours on a QWERTY keyboard (a slip of the finger).
fn neighbours(a: char, b: char) -> bool {
    const ROWS: [&str; 3] = ["qwertyuiop", "asdfghjkl", "zxcvbnm"];
    let at = |c: char| {
        ROWS.iter()
            .enumerate()
            .find_map(|(r, row)| row.find(c).map(|col| (r as i64, col as i64)))
    };
    let (Some((ra, ca)), Some((rb, cb))) = (at(a), at(b)) else {
        return false;
    };
    match ra - rb {
        0 => (ca - cb).abs() == 1,
        // b is on the row below a: the keys below a are at its column and the one before.
        -1 => cb == ca || cb == ca - 1,
        1 => ca == cb || ca == cb - 1,
        _ => false,
    }
}

/// The edits between `a` and `b` (insertions, deletions, swaps of neighbours, substitutions of
/// neighbouring keys; any other substitution costs 2, and with `no_substitution` every one does).
fn distance(a: &[char], b: &[char], no_substitution: bool) -> usize {
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let sub = if a[i - 1] == b[j - 1] {
                0
            } else if !no_substitution && neighbours(a[i - 1], b[j - 1]) {
                1
            } else {
                2
            };
            let mut best = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + sub);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[n][m]
}

/// Whether `form` is `target` with one letter doubled ("cutt", "scann").
fn doubled(form: &[char], target: &[char]) -> bool {
    form.len() == target.len() + 1
        && (1..form.len()).any(|k| {
            form[k] == form[k - 1] && form[..k].iter().chain(&form[k + 1..]).eq(target.iter())
        })
}

/// The edits from any of `forms` to `target` that a typo may have, if few enough: a doubled
/// letter; else, for targets of 4 letters or more, neither a prefix of the other ("joint" is no
/// "join", "welder" no "weld"), the same last letter or the last two swapped ("paitn"), and at
/// most one edit for targets of 4 to 6 letters (for 4, no
/// substitution), two for longer ones.
fn edits(forms: &[Vec<char>], target: &str) -> Option<usize> {
    let b: Vec<char> = target.chars().collect();
    forms
        .iter()
        .filter(|a| a.first() == b.first())
        .filter_map(|a| {
            if doubled(a, &b) {
                return Some(1);
            }
            let prefix = a.starts_with(&b) || b.starts_with(a);
            // An ending of its own is another word ("assembly" is no "assemble").
            let (n, m) = (a.len(), b.len());
            let same_end = a[n - 1] == b[m - 1]
                || (n >= 2 && m >= 2 && a[n - 1] == b[m - 2] && a[n - 2] == b[m - 1]);
            if b.len() < 4 || a.len() < 4 || prefix || !same_end {
                return None;
            }
            let allowed = if b.len() <= 6 { 1 } else { 2 };
            Some(distance(a, &b, b.len() == 4)).filter(|d| *d <= allowed)
        })
        .min()
}

/// The target `word` is a typo of, if any (see the module documentation); never for words of
/// fewer than 3 letters, names, or words the planner knows.
fn typo_of<'t>(word: &Word, first: bool, targets: &'t [Target]) -> Option<&'t Target> {
    let lower = word.lower();
    if lower.chars().count() < 3
        || !lower.chars().all(|c| c.is_ascii_alphabetic())
        || word.is_name(first)
        || known(word)
        || targets
            .iter()
            .any(|t| t.stem == word.stem || t.stem == lower)
    {
        return None;
    }
    let mut forms: Vec<Vec<char>> = vec![lower.chars().collect()];
    if word.stem != lower {
        forms.push(word.stem.chars().collect());
    }
    let scored: Vec<(usize, &Target)> = targets
        .iter()
        .filter_map(|t| edits(&forms, &t.form).map(|d| (d, t)))
        .collect();
    let best = scored.iter().map(|(d, _)| *d).min()?;
    let nearest: Vec<&Target> = scored
        .iter()
        .filter(|(d, _)| *d == best)
        .map(|(_, t)| *t)
        .collect();
    nearest
        .iter()
        .all(|t| t.group == nearest[0].group)
        .then(|| nearest[0])
}

/// Every word that is a typo of a target ([`typo_of`]) takes that target's stem; it keeps what
/// was written, so that a refusal names it as written.
pub(crate) fn correct_typos(words: &mut [Word], targets: &[Target]) {
    for i in 0..words.len() {
        let first = first_of_clause(words, i);
        if let Some(t) = typo_of(&words[i], first, targets) {
            words[i].stem = t.stem.clone();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::words::{stem, words};

    fn targets(groups: &[&[&str]]) -> Vec<Target> {
        groups
            .iter()
            .enumerate()
            .flat_map(|(group, ws)| {
                ws.iter().map(move |w| Target {
                    form: stem(w),
                    stem: stem(w),
                    group,
                })
            })
            .collect()
    }

    fn read(text: &str, targets: &[Target]) -> String {
        let mut w = words(text);
        correct_typos(&mut w, targets);
        w.into_iter().map(|w| w.stem).collect::<Vec<_>>().join(" ")
    }

    fn stems(text: &str) -> String {
        text.to_lowercase()
            .split(' ')
            .map(stem)
            .collect::<Vec<_>>()
            .join(" ")
    }

    #[test]
    fn typos_of_catalog_words_are_read_as_those_words() {
        let t = targets(&[
            &["photograph"],
            &["weigh", "height"],
            &["paint"],
            &["scan"],
            &["join"],
        ]);
        assert_eq!(
            read("Phtograph wiegh paitn scna heigth", &t),
            "photograph weigh paint scan height"
        );
        // Other words, names, short words, known words and words a catalog word begins are not
        // typos: "print" is no "paint" (r and a are not neighbours), nor "joint" a "join".
        let other = "print point joint with pain Scam";
        assert_eq!(read(other, &t), stems(other));
    }

    #[test]
    fn a_typo_is_read_on_the_word_as_written_and_a_doubled_letter_is_one_edit() {
        let t = targets(&[&["weld"], &["cut"], &["scan"]]);
        // "wled" has the stem "wl", too short to correct; as written it is "weld" swapped.
        assert_eq!(read("wled cutt scann", &t), "weld cut scan");
        // Doubling one letter of a word of 3 makes no other word of 3 a typo.
        assert_eq!(read("cat cup", &t), stems("cat cup"));
        // As written, a long word allows two edits where its stem allows one.
        let written = vec![Target {
            form: "measure".into(),
            stem: stem("measure"),
            group: 0,
        }];
        assert_eq!(read("msaure", &written), stem("measure"));
        let assemble = vec![Target {
            form: "assemble".into(),
            stem: stem("assemble"),
            group: 0,
        }];
        assert_eq!(read("assembly", &assemble), stem("assembly"));
    }

    #[test]
    fn a_word_as_near_to_two_skills_is_left_as_written() {
        // "ratdio" is one deletion from "ratio" and from "radio": in two skills, it is neither.
        let t = targets(&[&["ratio"], &["radio"]]);
        assert_eq!(read("ratdio", &t), stems("ratdio"));
        let same = targets(&[&["ratio", "radio"]]);
        assert_eq!(read("ratdio", &same), "ratio");
    }
}
