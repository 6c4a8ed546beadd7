//! The thesis's photo and diagram figures: a drawn schematic where one is
//! feasible, otherwise a box saying what the original shows and why it is
//! not regenerated (`springwing_figures::catalogue`). Every entry lives in
//! `data/thesis/placeholders.toml`; each is its own stage so the report
//! lists it in thesis order.

use anyhow::{Context, Result, anyhow};
use springwing_figures::catalogue::{Catalogue, Entry, KernelCurve, Kind};
use springwing_metrics::muscle::reduced_kernel::reduced_kernel;

use super::figure::{self, Source};
use crate::stage::{Ctx, NoParams, Stage};
use crate::table::Col;

pub const FILE: &str = "data/thesis/placeholders.toml";

/// Every placeholder stage, in thesis order (each has an entry in [`FILE`]).
pub const STAGES: [&str; 19] = [
    "fig1_1a",
    "fig1_2",
    "fig1_3a",
    "fig1_11",
    "fig2_1bc",
    "fig2_3",
    "fig2_5a",
    "fig3_1",
    "fig3_2ab",
    "fig3_8",
    "fig3_12ab",
    "fig4_1a",
    "fig4_1b",
    "fig4_2a",
    "fig4_3adg",
    "fig4_4bc",
    "fig_a1",
    "fig_c4",
    "fig_d4",
];

/// The stage drawing the entry of [`FILE`] whose `stage` is `name`.
pub fn figure(name: &'static str) -> Stage {
    Stage::new(name, file!(), run_figure)
        .path(FILE, &[])
        .outputs(&figure::OUTPUTS)
}

fn load(text: &str) -> Result<Catalogue> {
    toml::from_str(text).map_err(|e| anyhow!("{FILE}: {}", e.message()))
}

/// The figure of one entry: SVG, caption, source and data.
fn render(e: &Entry) -> Result<(String, String, Source, Vec<Col>)> {
    let kernels = e
        .kernel_kappas()
        .into_iter()
        .map(|kappa| {
            let kappa = kappa.context("a dsa_kernel panel needs kappa")?;
            let (t, force, t0) = reduced_kernel(kappa, 8.0, 301)?;
            Ok(KernelCurve {
                kappa,
                t,
                force,
                t0,
            })
        })
        .collect::<Result<Vec<_>>>()
        .with_context(|| format!("{FILE}: {}", e.number))?;
    let r = e.render(&kernels).map_err(|m| anyhow!("{FILE}: {m}"))?;
    // curves, or else the entry's one-row description
    let cols = if r.numbers.is_empty() {
        vec![
            Col::str("number", vec![e.number.clone()]),
            Col::str("title", vec![e.title.clone()]),
            Col::str("original", vec![e.original.clone()]),
            Col::str("not_regenerated", vec![e.why.clone()]),
        ]
    } else {
        r.numbers.into_iter().map(|(k, v)| Col::f64(k, v)).collect()
    };
    let source = match r.kind {
        Kind::Placeholder => Source::Placeholder {
            original: e.original.clone(),
        },
        Kind::Schematic => Source::Schematic,
    };
    Ok((r.svg, r.caption, source, cols))
}

fn run_figure(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let text =
        std::fs::read_to_string(ctx.path(FILE)?).with_context(|| format!("reading {FILE}"))?;
    let cat = load(&text)?;
    let e = cat
        .figure
        .iter()
        .find(|e| e.stage == ctx.stage)
        .with_context(|| format!("{FILE} has no entry with stage = \"{}\"", ctx.stage))?;
    let (svg, caption, source, cols) = render(e)?;
    figure::publish(ctx, &e.number, &e.title, &caption, source, &svg, cols)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn catalogue() -> Catalogue {
        load(include_str!("../../../data/thesis/placeholders.toml")).unwrap()
    }

    #[test]
    fn every_entry_has_a_stage_and_every_stage_an_entry() {
        let cat = catalogue();
        let listed: Vec<&str> = cat.figure.iter().map(|e| e.stage.as_str()).collect();
        assert_eq!(
            listed, STAGES,
            "placeholders.toml and STAGES disagree (order included)"
        );
        for e in &cat.figure {
            assert!(e.number.starts_with("Figure "), "{}", e.number);
            assert!(
                !e.original.is_empty() && !e.why.is_empty(),
                "{} lacks original/why",
                e.number
            );
            assert!(
                e.panel.is_empty() || !e.drawn.is_empty(),
                "{}: a schematic says what was drawn",
                e.number
            );
        }
    }

    #[test]
    fn every_entry_renders() {
        for e in &catalogue().figure {
            let (svg, caption, source, cols) =
                render(e).unwrap_or_else(|err| panic!("{}: {err:#}", e.number));
            assert!(svg.contains("<svg"), "{}", e.number);
            assert!(!cols.is_empty());
            match source {
                Source::Placeholder { original } => {
                    assert_eq!(original, e.original);
                    assert!(caption.contains(&e.why));
                }
                Source::Schematic => assert!(!e.panel.is_empty()),
                other => panic!("{}: unexpected source {other:?}", e.number),
            }
        }
    }

    #[test]
    fn bad_entries_are_named() {
        let bad = "[[figure]]\nnumber = \"Figure 9.9\"\nstage = \"x\"\ntitle = \"t\"\noriginal = \"o\"\nwhy = \"w\"\ndrawn = \"d\"\n[[figure.panel]]\nkind = \"teapot\"\n";
        let cat = load(bad).unwrap();
        let err = format!("{:#}", render(&cat.figure[0]).unwrap_err());
        assert!(
            err.contains("teapot") && err.contains("Figure 9.9"),
            "{err}"
        );
        assert!(load("[[figure]]\nnumber = 1\n").is_err());
    }
}
