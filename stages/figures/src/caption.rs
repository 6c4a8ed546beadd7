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

/// A value as a person would print it: the shortest form of the number
/// rounded to 12 significant digits, so unit conversions leave no float
/// noise (`0.0306 × 1e3` prints `30.6`, not `30.599999999999998`).
pub fn printed(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    format!("{rounded}")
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
    fn a_printed_value_has_no_float_noise() {
        assert_eq!(printed(0.0306 * 1e3), "30.6");
        assert_eq!(printed(0.1 + 0.2), "0.3");
        assert_eq!(printed(1.07e-3), "0.00107");
        assert_eq!(printed(123456.0), "123456");
        assert_eq!(printed(-2.5), "-2.5");
        // twelve digits survive
        assert_eq!(printed(3.14159265358), "3.14159265358");
    }

    #[test]
    fn markup_characters_are_escaped_and_verdicts_joined() {
        assert_eq!(escape_markup("t = t*"), "t \\= t\\*");
        assert_eq!(
            verdicts([("a_b", true), ("c", false)]),
            "“a\\_b”: holds; “c”: does not hold"
        );
    }
}
