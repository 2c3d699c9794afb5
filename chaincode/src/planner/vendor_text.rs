//! What a vendor may write into the catalog at `RegisterRobot`: every prompt carries the catalog,
//! so its text is bounded field by field, kept to one line, and its names are plain ASCII
//! identifiers that look like no other name of the catalog.
//!
//! Names: ASCII letters, digits, '_' and '-' only — the catalog's own names already are, and the
//! stand-ins read nothing else back from a prompt — so a Cyrillic "Аtlas" beside "Atlas" cannot
//! be registered. Between ASCII names, those equal once look-alike characters are folded
//! ([`skeleton`]: case, 0/O, 1/l/I, rn/m, vv/w) are refused too. The refusal names the name
//! a look-alike clashes with, which for a non-ASCII one takes a small map of the Cyrillic, Greek
//! and full-width letters that pass for Latin ones: a confusables crate would cover every script
//! to refuse what the ASCII rule refuses anyway.

use crate::contract::Outcome;
use crate::refuse;
use skillchain_api::planner::RobotTypeRecord;

/// Longest `role` of a robot type, in bytes (the paper's longest is 82).
pub const MAX_ROLE_BYTES: usize = 200;
/// Longest `description` of a skill, in bytes (the paper's longest is 57).
pub const MAX_DESCRIPTION_BYTES: usize = 200;
/// Longest `parameter` of a skill, in bytes: one word, such as "Location".
pub const MAX_PARAMETER_BYTES: usize = 40;
/// Longest phrase, in bytes (the paper's longest, with its '|' alternatives, is 119).
pub const MAX_PHRASE_BYTES: usize = 160;
/// Most phrases of one skill (the paper's most is 15).
pub const MAX_PHRASES_PER_SKILL: usize = 32;
/// Most bytes of text of one robot type, names, role, parameters, descriptions and phrases
/// together (the paper's largest holds 419): what each prompt carries per type.
pub const MAX_TYPE_TEXT_BYTES: usize = 4096;

/// Refuses a record whose text is over the limits, or has a line break or control character.
pub(super) fn check_text_fields(record: &RobotTypeRecord) -> Outcome<()> {
    let name = &record.name;
    check_line(
        &format!("the role of robot type {name}"),
        &record.role,
        MAX_ROLE_BYTES,
    )?;
    let mut total = name.len() + record.role.len();
    for skill in &record.skills {
        let what = format!("skill {name}:{}", skill.name);
        check_line(
            &format!("the description of {what}"),
            &skill.description,
            MAX_DESCRIPTION_BYTES,
        )?;
        check_line(
            &format!("the parameter of {what}"),
            &skill.parameter,
            MAX_PARAMETER_BYTES,
        )?;
        if let Some(c) = skill
            .parameter
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | ' ')))
        {
            refuse!("the parameter {:?} of {what} contains {c:?}; a parameter names what the skill acts on in letters, digits, spaces, '_' or '-' (e.g. \"Location\")", skill.parameter);
        }
        if skill.phrases.len() > MAX_PHRASES_PER_SKILL {
            refuse!(
                "{what} has {} phrases; at most {MAX_PHRASES_PER_SKILL} are accepted (join alternatives of one word with '|', e.g. \"check|verify barcode\")",
                skill.phrases.len()
            );
        }
        for phrase in &skill.phrases {
            check_line(&format!("a phrase of {what}"), phrase, MAX_PHRASE_BYTES)?;
        }
        total += skill.name.len()
            + skill.parameter.len()
            + skill.description.len()
            + skill.phrases.iter().map(String::len).sum::<usize>();
    }
    if total > MAX_TYPE_TEXT_BYTES {
        refuse!(
            "robot type {name} holds {total} bytes of names, role, parameters, descriptions and phrases; at most {MAX_TYPE_TEXT_BYTES} are accepted (every prompt carries them): shorten the descriptions or drop phrases"
        );
    }
    Ok(())
}

/// Refuses `text` (field `what`) over `max` bytes or with a control character.
fn check_line(what: &str, text: &str, max: usize) -> Outcome<()> {
    if text.len() > max {
        refuse!(
            "{what} is {} bytes; at most {max} are accepted: shorten it",
            text.len()
        );
    }
    if let Some(c) = text.chars().find(|c| c.is_control()) {
        refuse!(
            "{what} contains control character U+{:04X}; write it on one line, without tabs or control characters",
            c as u32
        );
    }
    Ok(())
}

/// Refuses name `name` (described as `what`, e.g. `robot type "Atlas"`) that is not plain ASCII
/// or that looks like one of `existing` (`(shown as, name)` pairs) without being it.
fn check_name<'a>(
    what: &str,
    name: &str,
    existing: impl IntoIterator<Item = (String, &'a str)> + Clone,
) -> Outcome<()> {
    let clash = || {
        existing
            .clone()
            .into_iter()
            .find(|(_, other)| *other != name && skeleton(other) == skeleton(name))
    };
    if let Some(c) = name.chars().find(|c| !c.is_ascii()) {
        let code = c as u32;
        match clash() {
            Some((shown, _)) => refuse!(
                "{what} has {c:?} (U+{code:04X}), which is not an ASCII letter: it reads as {shown}; use that name, or one of ASCII letters, digits, '_' and '-'"
            ),
            None => refuse!(
                "{what} has {c:?} (U+{code:04X}), which is not an ASCII letter; use ASCII letters, digits, '_' and '-' (other scripts have letters that look like Latin ones)"
            ),
        }
    }
    // A non-ASCII look-alike among `existing` is refused in its own turn, naming this one.
    if let Some((shown, _)) = clash().filter(|(_, other)| other.is_ascii()) {
        refuse!(
            "{what} looks like {shown} (they differ only in case or in look-alike characters: 0/O, 1/l/I, rn/m, vv/w); use that name itself, or one that reads differently"
        );
    }
    Ok(())
}

/// Refuses a record whose type name or skill names are not plain ASCII or look like another
/// type's name (`types`: those registered) or like another skill of the type.
pub(super) fn check_names(record: &RobotTypeRecord, types: &[RobotTypeRecord]) -> Outcome<()> {
    let type_name = &record.name;
    check_name(
        &format!("robot type {type_name:?}"),
        type_name,
        types.iter().map(|t| {
            (
                format!("the registered robot type {}", t.name),
                t.name.as_str(),
            )
        }),
    )?;
    let stored = types.iter().find(|t| t.name == *type_name);
    for skill in &record.skills {
        let siblings = record
            .skills
            .iter()
            .chain(stored.into_iter().flat_map(|t| &t.skills))
            .map(|s| (format!("skill {type_name}:{}", s.name), s.name.as_str()));
        check_name(
            &format!("skill {:?} of robot type {type_name}", skill.name),
            &skill.name,
            siblings,
        )?;
    }
    Ok(())
}

/// `name` with look-alike characters folded to one: the Latin letters that Cyrillic, Greek and
/// full-width ones pass for, lower case, then 0→o, 1/i→l, rn→m, vv→w.
fn skeleton(name: &str) -> String {
    let latin: String = name.chars().map(latin_look_alike).collect();
    latin
        .to_ascii_lowercase()
        .replace("rn", "m")
        .replace("vv", "w")
        .chars()
        .map(|c| match c {
            '0' => 'o',
            '1' | 'i' => 'l',
            c => c,
        })
        .collect()
}

/// The Latin letter `c` passes for, or `c`.
fn latin_look_alike(c: char) -> char {
    #[rustfmt::skip]
    const LOOK_ALIKES: &[(char, char)] = &[
        // Cyrillic
        ('А', 'A'), ('В', 'B'), ('Е', 'E'), ('Ѕ', 'S'), ('І', 'I'), ('Ј', 'J'), ('К', 'K'),
        ('М', 'M'), ('Н', 'H'), ('О', 'O'), ('Р', 'P'), ('С', 'C'), ('Т', 'T'), ('У', 'Y'),
        ('Х', 'X'), ('Ү', 'Y'), ('а', 'a'), ('е', 'e'), ('о', 'o'), ('р', 'p'), ('с', 'c'),
        ('у', 'y'), ('х', 'x'), ('ѕ', 's'), ('і', 'i'), ('ј', 'j'), ('һ', 'h'), ('ԁ', 'd'),
        ('ԛ', 'q'), ('ԝ', 'w'), ('ӏ', 'l'),
        // Greek
        ('Α', 'A'), ('Β', 'B'), ('Ε', 'E'), ('Ζ', 'Z'), ('Η', 'H'), ('Ι', 'I'), ('Κ', 'K'),
        ('Μ', 'M'), ('Ν', 'N'), ('Ο', 'O'), ('Ρ', 'P'), ('Τ', 'T'), ('Υ', 'Y'), ('Χ', 'X'),
        ('α', 'a'), ('ι', 'i'), ('κ', 'k'), ('ν', 'v'), ('ο', 'o'), ('ρ', 'p'), ('υ', 'u'),
    ];
    if ('！'..='～').contains(&c) {
        // Full-width forms sit at a fixed offset from ASCII.
        return char::from_u32(c as u32 - 0xFEE0).unwrap_or(c);
    }
    LOOK_ALIKES
        .iter()
        .find(|(from, _)| *from == c)
        .map_or(c, |(_, to)| *to)
}

#[cfg(test)]
mod tests {
    use super::skeleton;

    #[test]
    fn look_alikes_share_a_skeleton_and_other_names_do_not() {
        for (a, b) in [
            ("Atlas", "Аtlas"),
            ("Atlas", "At1as"),
            ("Atlas", "ATLAS"),
            ("Iris", "Ir1s"),
            ("Iris", "lris"),
            ("Modem", "Rnodem"),
            ("Welder", "Ｗelder"),
            ("Vulcan", "Vulсan"),
            ("Robo0", "RoboO"),
        ] {
            assert_eq!(skeleton(a), skeleton(b), "{a} {b}");
        }
        for (a, b) in [
            ("Atlas", "Vulcan"),
            ("Arm1", "Arm2"),
            ("Grasp", "Grip"),
            ("Cut", "Cat"),
        ] {
            assert_ne!(skeleton(a), skeleton(b), "{a} {b}");
        }
    }
}
