//! Caption text: captions are Typst markup, so text that comes from data or
//! from the thesis's own words is escaped before it goes into one.

/// Text made literal in Typst markup (every markup character escaped).
pub fn escape_markup(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if "\\*_$#[]<>@`~=-+/'\"".contains(c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// The tested findings of a figure as one caption sentence part:
/// “finding”: holds; “finding”: does not hold (each finding escaped, since
/// the thesis's words may hold markup characters, e.g. `t = t*`).
pub fn verdicts<'a>(findings: impl IntoIterator<Item = (&'a str, bool)>) -> String {
    findings
        .into_iter()
        .map(|(f, holds)| {
            let v = if holds { "holds" } else { "does not hold" };
            format!("“{}”: {v}", escape_markup(f))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_characters_are_escaped_and_verdicts_joined() {
        assert_eq!(escape_markup("t = t*"), "t \\= t\\*");
        assert_eq!(
            verdicts([("a_b", true), ("c", false)]),
            "“a\\_b”: holds; “c”: does not hold"
        );
    }
}
