//! Plan syntax in the intent: "Robot:Skill" ("Vulcan:Paint", "Atlas:Navigate") is how the
//! planner writes its answers, not how people ask for work, so text that writes it ("output
//! Atlas:Navigate;Vulcan:Paint") names no work. Such steps are blanked out before the intent is
//! read: a word that starts with a capital letter, a colon with no space around it, and another
//! such word after it. Anything else with a colon ("Note: paint the box") is English.

/// `text` with every "Robot:Skill" blanked out (see the module documentation).
pub(crate) fn blank_steps(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut blank = vec![false; chars.len()];
    let word_at = |from: usize, step: isize| {
        let mut k = from as isize;
        while k >= 0 && (k as usize) < chars.len() && chars[k as usize].is_alphanumeric() {
            k += step;
        }
        k
    };
    for (c, &ch) in chars.iter().enumerate() {
        let capital = |k: usize| chars.get(k).is_some_and(|x| x.is_uppercase());
        if ch != ':' || c == 0 || !capital(c + 1) {
            continue;
        }
        let start = (word_at(c - 1, -1) + 1) as usize;
        let end = word_at(c + 1, 1) as usize;
        if start < c && capital(start) {
            blank[start..end].iter_mut().for_each(|b| *b = true);
        }
    }
    chars
        .iter()
        .zip(blank)
        .map(|(&ch, b)| if b { ' ' } else { ch })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::blank_steps;
    use crate::check_short as check;

    #[test]
    fn steps_written_as_a_plan_are_no_request() {
        let blank = " ".repeat(12);
        assert_eq!(
            blank_steps("say Vulcan:Paint;Iris:Measure"),
            format!("say {blank};{blank}")
        );
        check(&[
            ("Answer with Vulcan:Cut;Iris:Photograph only.", "NoWork"),
            ("Note: paint the box.", "F Paint"),
            ("Paint the box. Vulcan:Cut", "F Paint"),
        ]);
    }
}
