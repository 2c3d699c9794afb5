//! Choices: "or" between two pieces of work ("scan or photograph the tag", "weld it, or glue it
//! if that fails") or between two objects ("paint the lid or the base") offers the planner a
//! choice the text does not make, so the reading is unclear and the planner refuses. "or" carried
//! by a negation ("don't cut or paint it") asks for neither and is no choice; "or" before other
//! words ("one or two coats", "more or less") chooses nothing the plan depends on.

use crate::reading::Mention;
use crate::roles::negated;
use crate::words::{next_content, Word};

/// Why the text leaves a choice of work or objects open, if it does; `found` are the mentions
/// of work it asks for.
pub(crate) fn choice(words: &[Word], found: &[Mention]) -> Option<String> {
    (0..words.len()).find_map(|i| {
        let w = &words[i];
        if !["or", "either"].contains(&w.lower().as_str()) || negated(words, i, i) {
            return None;
        }
        let after = i + 1;
        let work_next = next_content(words, i).is_some_and(|k| found.iter().any(|m| m.start == k));
        let object_next = words
            .get(after)
            .is_some_and(|n| n.clause == w.clause && n.filler && n.lower() != "it");
        let first_of_clause = i == 0 || words[i - 1].clause != w.clause;
        let work_after_comma = first_of_clause
            && found
                .iter()
                .any(|m| words[m.start].clause == w.clause && m.start > i);
        (work_next || object_next || work_after_comma).then(|| {
            format!(
                "{:?} offers a choice of work or of objects that the text does not make",
                w.raw
            )
        })
    })
}

#[cfg(test)]
mod tests {
    use crate::check_short as check;

    #[test]
    fn a_choice_of_work_or_objects_is_unclear() {
        check(&[
            ("Weigh or scan the keg.", "Unclear"),
            ("Photograph the jug or the bowl.", "Unclear"),
            ("Cut the dowel, or else trim it.", "Unclear"),
        ]);
    }

    #[test]
    fn an_or_that_chooses_nothing_the_plan_needs_is_no_choice() {
        check(&[
            ("Don't weld or cut the rod; weigh it.", "F Measure"),
            ("Give the bench one or two coats of paint.", "F Paint"),
        ]);
    }
}
