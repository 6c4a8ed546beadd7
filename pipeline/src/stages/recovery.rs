//! `recovery`: every estimate beside the truth its twin knows
//! (`recovery.csv`), summarised per experiment (its bias figures are
//! `recovery_figures`); `findings`: every tested finding of the thesis
//! (`findings.csv`).
//!
//! These are the only stages that read the lab's `truth.json`.

use std::collections::BTreeMap;

use anyhow::{Context, Result};
use springwing_lab::ExperimentTruth;
use springwing_metrics::recovery::{Guess, Known, Recovered, Summary, pair, summarise};

use super::evidence::{ESTIMATES, FINDINGS, Finding, gather};
use crate::numbering::order_key;
use crate::stage::{Ctx, NoParams, Stage};

/// Every estimate paired with its truth, for the bias figures.
pub const RECOVERED: &str = "recovered.json";

pub fn recovery(stages: &[Stage]) -> Stage {
    let mut stage = Stage::new("recovery", file!(), run_recovery)
        .outputs(&["recovery.json", "recovery.csv", RECOVERED])
        .export("recovery.csv", "recovery.csv");
    for s in stages {
        for o in ["truth.json", ESTIMATES] {
            if s.outputs.iter().any(|x| x == o) {
                stage = stage.input(&s.name, o);
            }
        }
    }
    stage
}

/// Recovery of one experiment, and of each of its quantities.
#[derive(serde::Serialize)]
struct ExperimentRecovery {
    experiment: String,
    summary: Summary,
    quantities: Vec<(String, Summary)>,
}

fn run_recovery(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let mut known = Vec::new();
    for id in ctx
        .input_digests()
        .keys()
        .filter(|k| k.ends_with(":truth.json"))
    {
        let stage = id.trim_end_matches(":truth.json");
        let path = ctx.input(stage, "truth.json")?;
        let t: ExperimentTruth = serde_json::from_slice(&std::fs::read(path)?)
            .with_context(|| format!("truth of stage `{stage}`"))?;
        known.extend(t.values.into_iter().map(|v| Known {
            experiment: t.experiment.clone(),
            quantity: v.quantity,
            trial: v.trial,
            truth: v.value,
        }));
    }
    // an estimate's JSON (`evidence::Estimate`) reads as a metrics `Guess`
    let guesses: Vec<Guess> = gather(ctx, ESTIMATES)?;
    let (rows, orphans, _unestimated) = pair(&known, &guesses);
    ctx.metric("estimates without a truth", orphans.len())?;
    let mut by_exp: BTreeMap<&str, Vec<&Recovered>> = BTreeMap::new();
    for r in &rows {
        by_exp.entry(&r.experiment).or_default().push(r);
    }
    let mut report = Vec::new();
    for (exp, rs) in &by_exp {
        let summary = summarise(rs.iter().copied());
        ctx.metric(
            &format!("{exp} median |rel error|"),
            summary.median_abs_rel_error,
        )?;
        if let Some(c) = summary.coverage() {
            ctx.metric(&format!("{exp} coverage"), c)?;
        }
        let mut by_q: BTreeMap<&str, Vec<&Recovered>> = BTreeMap::new();
        for r in rs {
            by_q.entry(&r.quantity).or_default().push(r);
        }
        let quantities: Vec<(String, Summary)> = by_q
            .iter()
            .map(|(q, v)| (q.to_string(), summarise(v.iter().copied())))
            .collect();
        report.push(ExperimentRecovery {
            experiment: exp.to_string(),
            summary,
            quantities,
        });
    }
    let all = summarise(&rows);
    ctx.metric("experiments", by_exp.len())?;
    ctx.metric("rows", all.rows)?;
    ctx.metric("median |rel error|", all.median_abs_rel_error)?;
    if let Some(c) = all.coverage() {
        ctx.metric("coverage", c)?;
    }
    std::fs::write(ctx.output(RECOVERED)?, serde_json::to_string(&rows)?)?;
    std::fs::write(
        ctx.output("recovery.json")?,
        serde_json::to_string_pretty(&serde_json::json!({
            "overall": all,
            "experiments": report,
        }))?,
    )?;
    std::fs::write(ctx.output("recovery.csv")?, recovery_csv(&rows))?;
    Ok(())
}

fn recovery_csv(rows: &[Recovered]) -> String {
    let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
    let mut csv = String::from("experiment,quantity,trial,truth,estimate,ci_low,ci_high\n");
    for r in rows {
        csv.push_str(&format!(
            "{},{},{},{:e},{:e},{},{}\n",
            quote(&r.experiment),
            quote(&r.quantity),
            quote(&r.trial),
            r.truth,
            r.estimate,
            num(r.ci_low),
            num(r.ci_high)
        ));
    }
    csv
}

/// A CSV field, quoted when it holds a comma, quote or newline.
pub fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

pub fn findings(stages: &[Stage]) -> Stage {
    let mut stage = Stage::new("findings", file!(), run_findings)
        .outputs(&["findings.json", "findings.csv"])
        .export("findings.csv", "findings.csv");
    for s in stages
        .iter()
        .filter(|s| s.outputs.iter().any(|o| o == FINDINGS))
    {
        stage = stage.input(&s.name, FINDINGS);
    }
    stage
}

fn run_findings(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let mut rows: Vec<Finding> = gather(ctx, FINDINGS)?;
    rows.sort_by_key(|f| order_key(&f.figure));
    let figures: std::collections::BTreeSet<&str> =
        rows.iter().map(|f| f.figure.as_str()).collect();
    ctx.metric("findings", rows.len())?;
    let untestable = rows.iter().filter(|f| f.untestable.is_some()).count();
    ctx.metric("hold", rows.iter().filter(|f| f.passes()).count())?;
    ctx.metric("tested", rows.len() - untestable)?;
    ctx.metric("untestable", untestable)?;
    ctx.metric(
        "fail on the thesis's own model too",
        rows.iter().filter(|f| f.self_contradicted()).count(),
    )?;
    ctx.metric("figures", figures.len())?;
    std::fs::write(ctx.output("findings.csv")?, findings_csv(&rows))?;
    std::fs::write(
        ctx.output("findings.json")?,
        serde_json::to_string_pretty(&rows)?,
    )?;
    Ok(())
}

/// `findings.csv`: one row per finding; `holds` is empty where the finding
/// cannot be tested on this run's inputs, and `untestable` says why;
/// `contradicted_by` names the thesis's own model or fit where that fails
/// the finding too.
fn findings_csv(rows: &[Finding]) -> String {
    let mut csv = String::from("figure,finding,where,holds,detail,untestable,contradicted_by\n");
    for f in rows {
        let holds = match f.untestable {
            Some(_) => String::new(),
            None => f.holds.to_string(),
        };
        csv.push_str(&format!(
            "{},{},{},{holds},{},{},{}\n",
            quote(&f.figure),
            quote(&f.finding),
            quote(&f.place),
            quote(&f.detail),
            quote(f.untestable.as_deref().unwrap_or("")),
            quote(f.contradicted_by.as_deref().unwrap_or(""))
        ));
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::super::evidence::Estimate;
    use super::*;

    #[test]
    fn an_untestable_finding_neither_holds_nor_fails() {
        let rows = [
            Finding::new("Figure 1.7", "a", "§1", true, "x".into()),
            Finding::new("Figure 4.1c", "b, c", "§4", true, "y".into())
                .untestable(Some("needs the species tree".into())),
            Finding::new("Figure 3.9", "d", "§3", false, "z".into())
                .contradicted_by(Some("Eq 3.25".into())),
        ];
        assert!(rows[0].passes() && !rows[1].passes() && !rows[2].passes());
        assert!(rows[2].self_contradicted() && !rows[0].self_contradicted());
        let csv = findings_csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "figure,finding,where,holds,detail,untestable,contradicted_by"
        );
        assert_eq!(lines[1], "Figure 1.7,a,§1,true,x,,");
        assert_eq!(
            lines[2],
            "Figure 4.1c,\"b, c\",§4,,y,needs the species tree,"
        );
        assert_eq!(lines[3], "Figure 3.9,d,§3,false,z,,Eq 3.25");
        // the reason survives the report's JSON; a tested finding has none
        let json = serde_json::to_value(&rows).unwrap();
        assert!(json[0].get("untestable").is_none());
        assert_eq!(json[1]["untestable"], "needs the species tree");
    }

    #[test]
    fn an_estimate_reads_back_as_the_guess_recovery_pairs() {
        let e = Estimate::new("ch1_sweep", "q", "t1", 2.5).interval(2.0, 3.0);
        let g: Guess = serde_json::from_str(&serde_json::to_string(&e).unwrap()).unwrap();
        assert_eq!(
            (g.experiment.as_str(), g.quantity.as_str(), g.trial.as_str()),
            ("ch1_sweep", "q", "t1")
        );
        assert_eq!(
            (g.estimate, g.ci_low, g.ci_high),
            (2.5, Some(2.0), Some(3.0))
        );
    }
}
