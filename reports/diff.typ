// `springwing diff --pdf`: the review of an analysis change.
#let d = json("diff.json")
#set page(paper: "a4", margin: 2cm, flipped: true)
#set text(font: "Libertinus Serif", size: 10pt)
#let num(v) = if v == none { [—] } else { str(calc.round(v, digits: 6)) }

= springwing diff
#raw(d.base) → #raw(d.head)

== Stages whose code or parameters changed (#d.stages.len())
#table(columns: (auto, 1fr), table.header([*stage*], [*change*]),
  ..d.stages.map(c => (raw(c.stage), c.what.join("; "))).flatten())

== Metrics that changed (#d.metrics.len(); #d.unchanged_metrics unchanged)
#table(columns: (1fr, auto, auto, auto, auto, auto),
  table.header([*metric*], [*old*], [*new*], [*change*], [*relative*], [*beyond tolerance*]),
  ..d.metrics.map(m => (raw(m.metric), num(m.old), num(m.new), num(m.abs),
    if m.rel == none [—] else [#calc.round(100 * m.rel, digits: 3) %],
    if m.exceeds [*yes*] else [no])).flatten())

== Figures that changed (#d.figures.len(); #d.unchanged_figures unchanged)
#table(columns: (1fr, auto, auto), table.header([*figure stage*], [*data*], [*image*]),
  ..d.figures.map(f => (raw(f.stage), if f.data_changed [changed] else [same], if f.image_changed [changed] else [same])).flatten())
