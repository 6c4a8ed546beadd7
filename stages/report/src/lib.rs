//! Compiles a Typst document to PDF in-process.
//!
//! The document and everything it reads (templates, generated data, figures)
//! are handed over as an in-memory file set, so compilation touches neither the
//! network nor the file system, and the fonts are the ones bundled with
//! `typst-assets`: the same inputs give the same PDF bytes on any machine.

pub mod lint;

use std::collections::{BTreeMap, HashMap};
use std::sync::OnceLock;

use typst::diag::{FileError, FileResult, Severity, SourceDiagnostic};
use typst::foundations::{Bytes, Datetime, Smart};
use typst::syntax::{FileId, RootedPath, Source, VirtualPath, VirtualRoot};
use typst::text::{Font, FontBook};
use typst::utils::LazyHash;
use typst::{Library, LibraryExt, World, WorldExt};
use typst_layout::PagedDocument;

/// A failed compilation, with every diagnostic as `file:line:col: message`.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("typst compilation failed:\n{0}")]
    Compile(String),
    #[error("PDF export failed:\n{0}")]
    Export(String),
    #[error("invalid virtual path {0:?}")]
    Path(String),
}

/// A Typst document: its main file and every file it may read, by virtual path.
pub struct Document {
    pub main: String,
    pub files: BTreeMap<String, Vec<u8>>,
    /// The document's date (year, month, day): fixed so output is reproducible.
    pub date: (i32, u8, u8),
    /// Stable identifier of the document, pinned into the PDF.
    pub ident: String,
}

/// Compiles the document and exports it to PDF bytes.
pub fn compile_pdf(doc: &Document) -> Result<Vec<u8>, ReportError> {
    let world = MemoryWorld::new(doc, library())?;
    let warned = typst::compile::<PagedDocument>(&world);
    let paged = warned
        .output
        .map_err(|errs| ReportError::Compile(world.describe(&errs)))?;
    let date = world.datetime();
    let options = typst_pdf::PdfOptions {
        ident: Smart::Custom(doc.ident.clone()),
        timestamp: Some(typst_pdf::Timestamp::new_utc(date)),
        ..Default::default()
    };
    typst_pdf::pdf(&paged, &options).map_err(|errs| ReportError::Export(world.describe(&errs)))
}

/// Compiles the same document for the web: one HTML page (Typst's HTML
/// export, math as MathML, images embedded), for `target() == "html"`.
pub fn compile_html(doc: &Document) -> Result<String, ReportError> {
    let world = MemoryWorld::new(doc, library())?;
    let warned = typst::compile::<typst_html::HtmlDocument>(&world);
    let html = warned
        .output
        .map_err(|errs| ReportError::Compile(world.describe(&errs)))?;
    typst_html::html(&html, &typst_html::HtmlOptions { pretty: true })
        .map_err(|errs| ReportError::Export(world.describe(&errs)))
}

/// Checks that `text` parses as Typst markup; the error says where it does not.
pub fn check_markup(text: &str) -> Result<(), String> {
    let node = typst::syntax::parse(text);
    let (errors, _) = node.errors_and_warnings();
    match errors.first() {
        None => Ok(()),
        Some(e) => Err(format!(
            "{} (in {:?})",
            e.message,
            text.chars().take(80).collect::<String>()
        )),
    }
}

pub use springwing_figures::caption::escape_markup;

fn fonts() -> &'static (LazyHash<FontBook>, Vec<Font>) {
    static FONTS: OnceLock<(LazyHash<FontBook>, Vec<Font>)> = OnceLock::new();
    FONTS.get_or_init(|| {
        let fonts: Vec<Font> = typst_assets::fonts()
            .flat_map(|data| Font::iter(Bytes::new(data)))
            .collect();
        (LazyHash::new(FontBook::from_fonts(&fonts)), fonts)
    })
}

/// The standard library with Typst's (experimental) HTML export enabled, so
/// one set of templates serves both targets (`target()` tells them apart).
fn library() -> &'static LazyHash<Library> {
    static LIBRARY: OnceLock<LazyHash<Library>> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        let features = [typst::Feature::Html].into_iter().collect();
        LazyHash::new(Library::builder().with_features(features).build())
    })
}

struct MemoryWorld {
    library: &'static LazyHash<Library>,
    main: FileId,
    files: HashMap<FileId, Bytes>,
    date: (i32, u8, u8),
}

fn file_id(path: &str) -> Result<FileId, ReportError> {
    let vpath = VirtualPath::new(path).map_err(|_| ReportError::Path(path.to_string()))?;
    Ok(RootedPath::new(VirtualRoot::Project, vpath).intern())
}

impl MemoryWorld {
    fn new(doc: &Document, library: &'static LazyHash<Library>) -> Result<Self, ReportError> {
        let mut files = HashMap::new();
        for (path, bytes) in &doc.files {
            files.insert(file_id(path)?, Bytes::new(bytes.clone()));
        }
        let main = file_id(&doc.main)?;
        if !files.contains_key(&main) {
            return Err(ReportError::Path(doc.main.clone()));
        }
        Ok(Self {
            library,
            main,
            files,
            date: doc.date,
        })
    }

    fn datetime(&self) -> Datetime {
        let (y, m, d) = self.date;
        Datetime::from_ymd_hms(y, m, d, 0, 0, 0).expect("valid document date")
    }

    fn describe(&self, diags: &[SourceDiagnostic]) -> String {
        let mut out = String::new();
        for d in diags {
            let place = d
                .span
                .id()
                .and_then(|id| {
                    let source = self.source(id).ok()?;
                    let range = self.range(d.span)?;
                    let lines = source.lines();
                    let line = lines.byte_to_line(range.start)? + 1;
                    let col = lines.byte_to_column(range.start)? + 1;
                    Some(format!("{}:{line}:{col}", id.vpath().get_without_slash()))
                })
                .unwrap_or_else(|| "<document>".into());
            let kind = if d.severity == Severity::Error {
                "error"
            } else {
                "warning"
            };
            out.push_str(&format!("{place}: {kind}: {}\n", d.message));
            for hint in &d.hints {
                out.push_str(&format!("  hint: {}\n", hint.v));
            }
        }
        out
    }
}

impl World for MemoryWorld {
    fn library(&self) -> &LazyHash<Library> {
        self.library
    }
    fn book(&self) -> &LazyHash<FontBook> {
        &fonts().0
    }
    fn main(&self) -> FileId {
        self.main
    }
    fn source(&self, id: FileId) -> FileResult<Source> {
        let bytes = self.file(id)?;
        let text = std::str::from_utf8(&bytes).map_err(|_| FileError::InvalidUtf8)?;
        Ok(Source::new(id, text.to_string()))
    }
    fn file(&self, id: FileId) -> FileResult<Bytes> {
        self.files
            .get(&id)
            .cloned()
            .ok_or_else(|| FileError::NotFound(id.vpath().get_without_slash().to_string().into()))
    }
    fn font(&self, index: usize) -> Option<Font> {
        fonts().1.get(index).cloned()
    }
    fn today(&self, _offset: Option<typst::foundations::Duration>) -> Option<Datetime> {
        Some(self.datetime())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(main: &str) -> Document {
        let mut files = BTreeMap::new();
        files.insert("main.typ".to_string(), main.as_bytes().to_vec());
        Document {
            main: "main.typ".into(),
            files,
            date: (2023, 6, 1),
            ident: "test".into(),
        }
    }

    #[test]
    fn compiles_a_page_to_pdf_deterministically() {
        let a = compile_pdf(&doc("= Title\nHello, springwing.")).unwrap();
        let b = compile_pdf(&doc("= Title\nHello, springwing.")).unwrap();
        assert!(a.starts_with(b"%PDF-"));
        assert_eq!(a, b);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let err = compile_pdf(&doc("Fine line\n#unknown-function()")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("main.typ:2:2"), "{msg}");
        assert!(msg.contains("unknown variable"), "{msg}");
    }

    #[test]
    fn markup_check_finds_unclosed_delimiters() {
        assert!(check_markup("fine $x^2$ and *bold*").is_ok());
        let err = check_markup("broken $x").unwrap_err();
        assert!(err.contains("unclosed"), "{err}");
        let text = "t* = 2 $x_1 [a] #b @c";
        assert!(check_markup(&escape_markup(text)).is_ok());
        let pdf = compile_pdf(&doc(&escape_markup(text))).unwrap();
        assert!(pdf.starts_with(b"%PDF-"));
    }

    #[test]
    fn missing_file_is_reported() {
        let err = compile_pdf(&doc("#image(\"nope.svg\")")).unwrap_err();
        assert!(err.to_string().contains("nope.svg"), "{err}");
    }

    /// The caption number format (`reports/lib/format.typ`), rendered by
    /// Typst itself and read back from the HTML export.
    fn formatted(calls: &[&str]) -> Vec<String> {
        let format = std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../reports/lib/format.typ"
        ))
        .unwrap();
        let body: String = calls
            .iter()
            .map(|c| format!("#html.elem(\"i\")[#{c}]\n"))
            .collect();
        let main = format!("#import \"/lib/format.typ\": *\n{body}");
        let doc = Document {
            main: "main.typ".into(),
            files: BTreeMap::from([
                ("main.typ".into(), main.into_bytes()),
                ("lib/format.typ".into(), format),
            ]),
            date: (2023, 6, 1),
            ident: "format-test".into(),
        };
        let html = compile_html(&doc).unwrap();
        html.split("<i>")
            .skip(1)
            .map(|s| s.split("</i>").next().unwrap().trim().to_string())
            .collect()
    }

    #[test]
    fn caption_numbers_have_fixed_significant_figures_and_none_is_said_in_words() {
        let cases = [
            ("num(0.5, sig: 2)", "0.50"),
            ("num(0.37812)", "0.378"),
            ("num(1234.5)", "1230"),
            ("num(1000)", "1000"),
            ("num(9.996)", "10.0"),
            ("num(0.1 + 0.2)", "0.300"),
            ("num(-0.01234)", "\u{2212}0.0123"),
            ("num(30.599999999999998)", "30.6"),
            ("num(2.5e-7, sig: 2)", "2.5 × 10<sup>\u{2212}7</sup>"),
            (
                "num(-9.999e-12, sig: 3)",
                "\u{2212}1.00 × 10<sup>\u{2212}11</sup>",
            ),
            ("num(12345678)", "1.23 × 10<sup>7</sup>"),
            ("printed(2.4e-11)", "2.4 × 10<sup>\u{2212}11</sup>"),
            ("printed(0.0076)", "0.0076"),
            ("printed(203)", "203"),
            ("printed(0.50)", "0.5"),
            ("printed(123.4)", "123.4"),
            ("num(0)", "0"),
            ("pct(0.0008)", "0.080 %"),
            ("pct(0.552, sig: 3)", "55.2 %"),
            ("count(10000.0)", "10000"),
            ("num(none)", "<em>not computed</em>"),
            ("pct(\"NaN\")", "<em>not computed</em>"),
        ];
        let got = formatted(&cases.map(|c| c.0));
        for ((call, want), got) in cases.iter().zip(&got) {
            assert_eq!(got, want, "{call}");
        }
    }
}
