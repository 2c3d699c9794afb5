//! How deep a stored JSON value may nest, and how deep a text nests, counted without parsing it.

/// Deepest nesting of arrays and objects a stored JSON argument may have. A stored value sits
/// inside other records (a step's result inside its job, the job inside a page of ListJobs), and
/// every reader refuses JSON nested over 128 deep: without this bound one accepted argument
/// could make its record, and every listing holding it, unreadable for everyone.
pub const MAX_JSON_DEPTH: usize = 16;

/// How deep arrays and objects nest in JSON `text` (0 for a scalar), counted without parsing it
/// (so a text too deep to parse still has a depth); brackets inside strings do not count.
pub fn json_depth(text: &str) -> usize {
    let (mut depth, mut deepest) = (0usize, 0usize);
    let (mut in_string, mut escaped) = (false, false);
    for byte in text.bytes() {
        if in_string {
            match byte {
                _ if escaped => escaped = false,
                b'\\' => escaped = true,
                b'"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match byte {
            b'"' => in_string = true,
            b'[' | b'{' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    deepest
}

#[cfg(test)]
mod tests {
    use super::json_depth;

    #[test]
    fn depth_counts_arrays_and_objects_but_not_brackets_in_strings() {
        assert_eq!(json_depth("null"), 0);
        assert_eq!(json_depth(r#""[[{""#), 0);
        assert_eq!(json_depth(r#"{"a":[1,{"b":[]}]}"#), 4);
        assert_eq!(json_depth(r#"["\"[[[", []]"#), 2);
        assert_eq!(json_depth(&"[".repeat(126)), 126);
    }
}
