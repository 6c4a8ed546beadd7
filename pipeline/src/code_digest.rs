//! What a stage's code version digests, exactly: the Rust it runs, not its
//! comments or tests, and the locked packages it can reach, not every
//! package of `Cargo.lock`. `build.rs` includes this module, so the code
//! versions compiled into the binary are computed by the functions tested
//! here.
//!
//! | part of a stage's key | what it covers | what it leaves out, and why |
//! |---|---|---|
//! | code | the tokens of the stage's file, of the pipeline modules it reaches and of every science crate it names (with theirs) | comments and doc comments (they cannot change a result); `#[cfg(test)]` items, `tests/`, `benches/`, `examples/` (never run by a stage); formatting |
//! | dependencies | name, version and source of every locked package in the closure of the external crates that code names and that its science crates depend on | packages outside that closure (bumping `clap` reruns no analysis) |
//! | compiler | `rustc -V` | nothing: codegen can change floating-point results |
//!
//! Paths enter as paths relative to the workspace root, never absolute, and
//! no file's modification time enters at all, so two checkouts of one
//! revision give the same keys.

use std::collections::{BTreeMap, BTreeSet};

/// Rust source as the compiler sees it, for digesting: its tokens with doc
/// comments and `#[cfg(test)]` items removed (ordinary comments and layout
/// are not tokens). `None` when the text does not lex; then hash it raw.
pub fn rust_tokens(text: &str) -> Option<String> {
    let tokens: proc_macro2::TokenStream = text.parse().ok()?;
    let mut out = String::new();
    write_tokens(tokens, &mut out);
    Some(out)
}

fn write_tokens(tokens: proc_macro2::TokenStream, out: &mut String) {
    use proc_macro2::{Delimiter, TokenTree};
    let mut it = tokens.into_iter().peekable();
    while let Some(t) = it.next() {
        // `#[...]` or `#![...]`: an attribute
        if let TokenTree::Punct(p) = &t
            && p.as_char() == '#'
        {
            let mut inner = false;
            if let Some(TokenTree::Punct(bang)) = it.peek()
                && bang.as_char() == '!'
            {
                inner = true;
            }
            let mut look = it.clone();
            if inner {
                look.next();
            }
            if let Some(TokenTree::Group(g)) = look.peek()
                && g.delimiter() == Delimiter::Bracket
            {
                let body = g.stream().to_string();
                let first = body.split([' ', '=', '(']).next().unwrap_or("");
                if first == "doc" {
                    // a doc comment: drop the attribute
                    if inner {
                        it.next();
                    }
                    it.next();
                    continue;
                }
                if !inner && body.replace(' ', "") == "cfg(test)" {
                    // a test-only item: drop the attribute and the item,
                    // which ends at its first `;` or brace group
                    it.next();
                    for t in it.by_ref() {
                        match &t {
                            TokenTree::Punct(p) if p.as_char() == ';' => break,
                            TokenTree::Group(g) if g.delimiter() == Delimiter::Brace => break,
                            _ => {}
                        }
                    }
                    continue;
                }
            }
        }
        match t {
            TokenTree::Group(g) => {
                let (open, close) = match g.delimiter() {
                    Delimiter::Parenthesis => ("(", ")"),
                    Delimiter::Brace => ("{", "}"),
                    Delimiter::Bracket => ("[", "]"),
                    Delimiter::None => ("", ""),
                };
                out.push_str(open);
                write_tokens(g.stream(), out);
                out.push_str(close);
                out.push(' ');
            }
            TokenTree::Punct(p) => {
                out.push(p.as_char());
                // joint punctuation (`::`, `->`) stays joined
                if p.spacing() == proc_macro2::Spacing::Alone {
                    out.push(' ');
                }
            }
            other => {
                out.push_str(&other.to_string());
                out.push(' ');
            }
        }
    }
}

/// One `[[package]]` of `Cargo.lock`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Locked {
    pub name: String,
    pub version: String,
    pub source: String,
    /// Names (possibly `name version`) of the packages it depends on.
    pub dependencies: Vec<String>,
}

/// The packages of a `Cargo.lock` (format version 3 or 4), by name; a name
/// locked at several versions keeps all of them.
pub fn parse_lock(lock: &str) -> BTreeMap<String, Vec<Locked>> {
    let mut out: BTreeMap<String, Vec<Locked>> = BTreeMap::new();
    for block in lock.split("[[package]]").skip(1) {
        let field = |key: &str| -> String {
            block
                .lines()
                .find_map(|l| l.strip_prefix(&format!("{key} = \"")))
                .and_then(|v| v.strip_suffix('"'))
                .unwrap_or_default()
                .to_string()
        };
        let dependencies = block
            .split_once("dependencies = [")
            .map(|(_, rest)| {
                rest.split(']')
                    .next()
                    .unwrap_or("")
                    .split('"')
                    .skip(1)
                    .step_by(2)
                    .map(String::from)
                    .collect()
            })
            .unwrap_or_default();
        let p = Locked {
            name: field("name"),
            version: field("version"),
            source: field("source"),
            dependencies,
        };
        out.entry(p.name.clone()).or_default().push(p);
    }
    out
}

/// Every locked package reachable from `roots` (package names), as
/// `name version source` lines in sorted order.
pub fn lock_closure(lock: &BTreeMap<String, Vec<Locked>>, roots: &[String]) -> Vec<String> {
    let mut seen: BTreeSet<(String, String)> = BTreeSet::new();
    let mut todo: Vec<String> = roots.to_vec();
    while let Some(dep) = todo.pop() {
        // a dependency is `name` or, when several versions are locked, `name version`
        let (name, version) = match dep.split_once(' ') {
            Some((n, v)) => (n.to_string(), Some(v.to_string())),
            None => (dep.clone(), None),
        };
        for p in lock.get(&name).into_iter().flatten() {
            if version.as_ref().is_some_and(|v| *v != p.version) {
                continue;
            }
            if seen.insert((p.name.clone(), p.version.clone())) {
                todo.extend(p.dependencies.iter().cloned());
            }
        }
    }
    seen.into_iter()
        .map(|(n, v)| {
            let source = &lock[&n]
                .iter()
                .find(|p| p.version == v)
                .expect("seen")
                .source;
            format!("{n} {v} {source}")
        })
        .collect()
}

/// External crates a piece of Rust names as `name::` (as package names, `_`
/// read as `-` when the lock knows it so), among the packages of `lock`.
pub fn crates_named(text: &str, lock: &BTreeMap<String, Vec<Locked>>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices("::") {
        // source text writes `a::b`, the token text of `rust_tokens` `a ::b`
        let head = text[..i].trim_end();
        let start = head
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .map_or(0, |j| j + 1);
        // `a::b::c` names `a` only; skip the inner segments
        if head[..start].trim_end().ends_with("::") {
            continue;
        }
        let ident = &head[start..];
        if ident.is_empty() {
            continue;
        }
        for name in [ident.to_string(), ident.replace('_', "-")] {
            if lock.contains_key(&name) {
                out.insert(name);
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_docs_layout_and_tests_do_not_change_the_tokens() {
        let a = "/// Doc.\nfn f(x: f64) -> f64 {\n    // why\n    x * 2.0\n}\n";
        let b = "//! Module doc.\n#![doc = \"more\"]\nfn f(x: f64)->f64{ x*2.0 } /* block */\n\
                 #[cfg(test)]\nmod tests { #[test] fn t() { assert!(true); } }\n\
                 #[cfg(test)]\nuse std::fmt;\n";
        assert_eq!(rust_tokens(a), rust_tokens(b));
    }

    #[test]
    fn code_and_strings_change_the_tokens() {
        let base = rust_tokens("fn f(x: f64) -> f64 { x * 2.0 }");
        assert_ne!(base, rust_tokens("fn f(x: f64) -> f64 { x * 3.0 }"));
        assert_ne!(
            rust_tokens("const C: &str = \"a // b\";"),
            rust_tokens("const C: &str = \"a\";")
        );
        // an attribute other than doc or cfg(test) is code
        assert_ne!(
            base,
            rust_tokens("#[inline] fn f(x: f64) -> f64 { x * 2.0 }")
        );
        assert_ne!(
            rust_tokens("#[cfg(feature = \"x\")] fn g() {}"),
            rust_tokens("fn g() {}")
        );
        // joint punctuation is kept apart from spaced punctuation
        assert_ne!(rust_tokens("a::b"), rust_tokens("a: :b"));
    }

    const LOCK: &str = r#"
version = 4

[[package]]
name = "app"
version = "0.1.0"
dependencies = [
 "clap",
 "serde",
]

[[package]]
name = "clap"
version = "4.5.0"
source = "registry+https://github.com/rust-lang/crates.io-index"
dependencies = [
 "strsim",
]

[[package]]
name = "serde"
version = "1.0.200"
source = "registry+https://github.com/rust-lang/crates.io-index"
dependencies = [
 "serde_derive",
]

[[package]]
name = "serde_derive"
version = "1.0.200"
source = "registry+https://github.com/rust-lang/crates.io-index"

[[package]]
name = "strsim"
version = "0.11.0"
source = "registry+https://github.com/rust-lang/crates.io-index"

[[package]]
name = "rand"
version = "0.8.5"
source = "registry+https://github.com/rust-lang/crates.io-index"

[[package]]
name = "rand"
version = "0.9.1"
source = "registry+https://github.com/rust-lang/crates.io-index"
"#;

    #[test]
    fn closure_follows_dependencies_and_leaves_out_the_rest() {
        let lock = parse_lock(LOCK);
        let c = lock_closure(&lock, &["serde".to_string()]);
        assert_eq!(c.len(), 2);
        assert!(c[0].starts_with("serde 1.0.200 registry+"));
        assert!(c[1].starts_with("serde_derive 1.0.200"));
        // bumping clap changes a closure that reaches it, not serde's
        let bumped = parse_lock(&LOCK.replace("4.5.0", "4.6.0"));
        assert_eq!(lock_closure(&bumped, &["serde".to_string()]), c);
        assert_ne!(
            lock_closure(&bumped, &["clap".to_string()]),
            lock_closure(&lock, &["clap".to_string()])
        );
        // `name version` picks one of several locked versions
        let r = lock_closure(&lock, &["rand 0.9.1".to_string()]);
        assert_eq!(
            r,
            ["rand 0.9.1 registry+https://github.com/rust-lang/crates.io-index"]
        );
        assert_eq!(lock_closure(&lock, &["rand".to_string()]).len(), 2);
    }

    #[test]
    fn named_crates_are_path_roots_only() {
        let lock = parse_lock(LOCK);
        let named = crates_named(
            "use serde::Serialize; let x = app::clap::Y; std::fs::x();",
            &lock,
        );
        assert_eq!(
            named.into_iter().collect::<Vec<_>>(),
            ["app".to_string(), "serde".to_string()]
        );
        let named = crates_named("serde_derive::X", &lock);
        assert!(named.contains("serde_derive"));
        // the token text the code versions digest names them just the same
        let tokens =
            rust_tokens("use serde::Serialize; let x = app::clap::Y; std::fs::x();").unwrap();
        assert_eq!(
            crates_named(&tokens, &lock).into_iter().collect::<Vec<_>>(),
            ["app".to_string(), "serde".to_string()],
            "{tokens}"
        );
    }
}
