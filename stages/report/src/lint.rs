//! Defects a reader sees at once in the rendered report, found in its text
//! (one string per page, e.g. `pdftotext` output split at form feeds): a
//! value printed as `NaN` or `inf`, Typst markup printed raw, float noise
//! (`30.599999999999998`), a negative zero (`-0.0`), and a provenance line
//! on a page that holds no figure or table caption.

/// One defect: the 1-based page, what is wrong, and the line it is on.
#[derive(Debug, Clone, PartialEq)]
pub struct Defect {
    pub page: usize,
    pub kind: &'static str,
    pub line: String,
}

/// The wording by which a number that came out not-a-number is reported on
/// purpose (the scorecard's "computed: NaN"): stated, not printed as a value.
const STATED_NAN: &str = "computed: NaN";

/// Every defect of the pages, in page order.
pub fn lint_pages(pages: &[&str]) -> Vec<Defect> {
    let mut out = Vec::new();
    for (i, page) in pages.iter().enumerate() {
        let page = &without_stated_nan(page);
        let defect = |kind, line: &str| Defect {
            page: i + 1,
            kind,
            line: line.trim().to_string(),
        };
        for line in page.lines() {
            if has_non_finite(line) {
                out.push(defect("not-a-number printed as a value", line));
            }
            if has_raw_markup(line) {
                out.push(defect("raw Typst markup", line));
            }
            if has_float_noise(line) {
                out.push(defect("float noise", line));
            }
            if has_negative_zero(line) {
                out.push(defect("negative zero", line));
            }
        }
        if let Some(line) = page.lines().find(|l| is_provenance(l))
            && !page.lines().any(is_caption)
        {
            out.push(defect("provenance line on a page without its figure", line));
        }
    }
    out
}

/// Panels a caption names, as "(c)", that its figure does not draw, judged
/// by the figure's panel labels (the bold single letters small multiples
/// write above their panels). A figure without panel labels is one panel
/// and is not judged; a sentence that says a panel is not drawn (or not
/// regenerated, or a placeholder) may name it.
pub fn missing_panels(caption: &str, svg: &str) -> Vec<char> {
    let drawn: Vec<char> = svg
        .match_indices("font-weight=\"bold\">")
        .filter_map(|(i, key)| {
            let rest = &svg[i + key.len()..];
            let label = rest[..rest.find('<')?].trim();
            // "c", or a sub-panel of c: "c (ii)"
            let mut chars = label.chars();
            match (chars.next(), chars.as_str()) {
                (Some(c), rest)
                    if c.is_ascii_lowercase() && (rest.is_empty() || rest.starts_with(" (")) =>
                {
                    Some(c)
                }
                _ => None,
            }
        })
        .collect();
    if drawn.is_empty() {
        return Vec::new();
    }
    let excused = |sentence: &str| {
        ["not drawn", "not regenerated", "placeholder"]
            .iter()
            .any(|w| sentence.to_lowercase().contains(w))
    };
    let named = caption
        .split(". ")
        .filter(|sentence| !excused(sentence))
        .flat_map(|sentence| {
            sentence.as_bytes().windows(3).filter_map(|w| match w {
                [b'(', c, b')'] if c.is_ascii_lowercase() => Some(*c as char),
                _ => None,
            })
        });
    let mut missing: Vec<char> = named.filter(|c| !drawn.contains(c)).collect();
    missing.sort();
    missing.dedup();
    missing
}

/// Words of a line: runs of letters, digits and `.`, with their neighbours.
fn words(line: &str) -> impl Iterator<Item = (Option<char>, &str)> {
    let mut prev = None;
    line.split_inclusive(|c: char| !(c.is_alphanumeric() || c == '.'))
        .map(move |chunk| {
            let word = chunk.trim_end_matches(|c: char| !(c.is_alphanumeric() || c == '.'));
            let before = prev;
            prev = chunk.chars().last();
            (before, word)
        })
}

/// The page with every "computed: NaN" removed, also where a table cell
/// breaks it across lines.
fn without_stated_nan(page: &str) -> String {
    let (head, tail) = STATED_NAN.split_once(' ').expect("two words");
    let mut out = String::with_capacity(page.len());
    let mut rest = page;
    while let Some(at) = rest.find(head) {
        let after = &rest[at + head.len()..];
        let next = after.trim_start();
        match next.strip_prefix(tail) {
            Some(beyond) => {
                out.push_str(&rest[..at]);
                rest = beyond;
            }
            None => {
                out.push_str(&rest[..at + head.len()]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

fn has_non_finite(line: &str) -> bool {
    words(line).any(|(_, w)| matches!(w, "NaN" | "nan" | "inf" | "Inf" | "infinity" | "Infinity"))
}

fn has_raw_markup(line: &str) -> bool {
    const MARKUP: [&str; 9] = [
        "#super[", "#sub[", "#text(", "#emph[", "#strong[", "#h(", "#v(", "#box(", "#[",
    ];
    MARKUP.iter().any(|m| line.contains(m))
        || line.contains('$')
        || line.contains('^')
        || line.contains("_{")
}

/// Six or more 0s or 9s after the decimal point and before a last digit:
/// the tail of a binary float printed in full.
fn has_float_noise(line: &str) -> bool {
    words(line).any(|(_, w)| {
        let Some((int, frac)) = w.split_once('.') else {
            return false;
        };
        if int.is_empty() || !int.chars().all(|c| c.is_ascii_digit()) || frac.len() < 8 {
            return false;
        }
        let digits: Vec<char> = frac.chars().take_while(char::is_ascii_digit).collect();
        digits.windows(6).enumerate().any(|(at, run)| {
            let same = run.iter().all(|c| *c == run[0]) && (run[0] == '0' || run[0] == '9');
            same && at > 0 && digits.len() > at + 6
        })
    })
}

fn has_negative_zero(line: &str) -> bool {
    words(line).any(|(before, w)| {
        matches!(before, Some('-' | '−'))
            && w.strip_prefix('0').is_some_and(|rest| {
                rest.is_empty() || (rest.starts_with('.') && rest[1..].chars().all(|c| c == '0'))
            })
    })
}

/// The provenance line under every figure: `stage NAME · key …`.
fn is_provenance(line: &str) -> bool {
    line.trim_start().starts_with("stage ") && line.contains(" · key ")
}

/// A caption's first line: `Figure 1.9b. …` or `Table D.1. …`.
fn is_caption(line: &str) -> bool {
    let line = line.trim_start();
    ["Figure ", "Table "].iter().any(|p| {
        line.strip_prefix(p).is_some_and(|rest| {
            let number = rest.split(". ").next().unwrap_or("");
            !number.is_empty()
                && number.len() < 12
                && number
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_alphanumeric())
                && rest.len() > number.len()
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(page: &str) -> Vec<&'static str> {
        lint_pages(&[page]).into_iter().map(|d| d.kind).collect()
    }

    #[test]
    fn each_defect_is_found_and_clean_text_passes() {
        assert_eq!(
            kinds("amplitude 394.4 ± NaN deg"),
            ["not-a-number printed as a value"]
        );
        assert_eq!(
            kinds("the largest t0/Tn is inf"),
            ["not-a-number printed as a value"]
        );
        assert_eq!(kinds("N m#super[−1]"), ["raw Typst markup"]);
        assert_eq!(kinds("$1/2 rho tilde(C)_D$"), ["raw Typst markup"]);
        assert_eq!(kinds("0.073 N^−1.745"), ["raw Typst markup"]);
        assert_eq!(kinds("radius 30.599999999999998 mm"), ["float noise"]);
        assert_eq!(kinds("0.30000000000000004"), ["float noise"]);
        assert_eq!(kinds("-0.0"), ["negative zero"]);
        assert_eq!(kinds("axis −0 to 5"), ["negative zero"]);
        assert_eq!(
            kinds("stage fig1_2 · key 050ab99f339f · parameters 6e46dd10de"),
            ["provenance line on a page without its figure"]
        );
        for clean in [
            "Figure 1.9b. Theoretical dynamic efficiency\nstage fig1_9b · key 0a1b · parameters 2c",
            "η = 0.93 at N = 2.0; infinite-time limit; Nanjing; information",
            "values −0.05, −0.5, -10.0 and 0.0; 1.000000 exactly; 2.5e-07",
            "the metric (computed: NaN) is shown as computed",
            "a cell (computed:\nNaN (the fit failed)",
            "Table D.1. Hawkmoth morphology 30.6 mm",
            "1.0000000 and 0.9999999",
        ] {
            assert_eq!(kinds(clean), Vec::<&str>::new(), "{clean}");
        }
    }

    #[test]
    fn a_caption_naming_a_panel_the_figure_lacks_is_found() {
        let svg = |labels: &[&str]| {
            labels
                .iter()
                .map(|l| format!("<text font-weight=\"bold\">{l}</text>"))
                .collect::<String>()
        };
        assert_eq!(
            missing_panels("(a) traces; (c) fits", &svg(&["a", "b"])),
            vec!['c']
        );
        assert!(missing_panels("(a) traces; (b) fits", &svg(&["a", "b"])).is_empty());
        // sub-panels "b (i)", "b (ii)" draw panel b; a word is not a panel
        assert!(missing_panels("(b) power; (c) work", &svg(&["b (i)", "c (ii)"])).is_empty());
        assert_eq!(
            missing_panels("(b) power; (d) work", &svg(&["b (i)", "c"])),
            vec!['d']
        );
        assert_eq!(missing_panels("(b) power", &svg(&["c", "bees"])), vec!['b']);
        // a sentence saying the panel is not drawn may name it
        assert!(
            missing_panels("(b) fits. Panel (a) is not drawn. (b) again", &svg(&["b"])).is_empty()
        );
        assert!(missing_panels("(b) fits. Not drawn: panel (a)", &svg(&["b"])).is_empty());
        assert_eq!(
            missing_panels("(b) fits. (a) shows traces", &svg(&["b"])),
            vec!['a']
        );
        // one panel: nothing to judge; a bold word is not a panel label
        assert!(missing_panels("(c) fits", "<svg/>").is_empty());
        assert!(missing_panels("(c) fits", &svg(&["Figure 1.2"])).is_empty());
    }

    #[test]
    fn defects_name_their_page() {
        let d = lint_pages(&["Figure 1.1. Fine", "Figure 1.2. Bad NaN"]);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].page, 2);
        assert_eq!(d[0].line, "Figure 1.2. Bad NaN");
    }
}
