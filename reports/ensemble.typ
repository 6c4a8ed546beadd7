// `springwing ensemble`: the virtual lab's numbers over many seeds, so a
// reader can tell a result of the physics from one seed's noise.
#let d = json("ensemble.json")
#set page(paper: "a4", margin: 2cm)
#set text(font: "Libertinus Serif", size: 10pt)
#set table(stroke: 0.4pt + luma(180))
#show table: set text(size: 8pt)
// long tables run over pages
#show figure: set block(breakable: true)
#let num(v) = if v == none { [—] } else {
  let r = calc.round(v, digits: 4)
  if r == 0 { [0] } else if calc.abs(v) >= 1e5 or calc.abs(v) < 1e-3 { [#calc.round(v / calc.pow(10, calc.floor(calc.log(calc.abs(v)))), digits: 3) × 10#super[#calc.floor(calc.log(calc.abs(v)))]] } else { [#r] }
}
#let pct(v) = if v == none { [—] } else if v != 0 and calc.abs(v) < 0.001 { [#calc.round(100 * v, digits: 4) %] } else { [#calc.round(100 * v, digits: 1) %] }
#let n = d.seeds.len()
#let half = d.rows.filter(r => r.evidence == "predicted")
#let held = half.filter(r => 2 * r.matched >= r.seeds)

= Seed ensemble: #n seeds (#d.profile profile)
Seeds #d.seeds.first() to #d.seeds.last(). Every member is an ordinary run with its seed; stages that use no seed ran once and are shared. A row below varies only through the virtual lab's noise and specimen draws.

#figure(
  table(columns: (auto, 1fr, auto, auto, auto, auto, auto, auto),
    align: (right, left, left, right, right, right, right, right),
    table.header([*\#*], [*row*], [*evidence*], [*thesis*], [*mean*], [*SD*], [*5–95 %*], [*matches*]),
    ..d.rows.enumerate().map(((i, r)) => (
      [#(i + 1)], raw(r.id), [#r.evidence], num(r.thesis), num(r.mean), num(r.sd),
      [#num(r.q05) – #num(r.q95)], [#r.matched / #r.seeds])).flatten()),
  caption: [Table E.1. Scorecard rows from the virtual lab over #n seeds. Of #half.len() predicted rows, #held.len() match the thesis within tolerance in at least half of the seeds.],
  kind: table, supplement: none, numbering: none,
)

#if d.figure [
  #figure(image("spread.svg", width: 100%),
    caption: [Figure E.1. The rows of Table E.1 as ours / thesis: the seeds' mean ± SD (blue) beside the tolerance the scorecard allows (grey, around 1); a row whose thesis value is zero is left out.],
    supplement: none, numbering: none)
] else [
  No row of Table E.1 has a finite value over the seeds, so Figure E.1 is not drawn.
]

#figure(
  table(columns: (1fr, auto), align: (left, right),
    table.header([*finding*], [*holds in*]),
    ..d.findings.map(f => ([#f.name], [#pct(f.holds) of #f.seeds])).flatten()),
  caption: [Table E.2. The share of seeds in which each tested finding holds (#d.findings.filter(f => f.holds == 1).len() of #d.findings.len() hold in every seed).],
  kind: table, supplement: none, numbering: none,
)

#if d.recovery.len() > 0 [
  #figure(
    table(columns: (1fr, auto, auto, auto, auto), align: (left, right, right, right, right),
      table.header([*experiment*], [*median rel. error (mean)*], [*(95 % of seeds below)*], [*coverage (mean)*], [*coverage (worst seed)*]),
      ..d.recovery.map(r => (raw(r.experiment), pct(r.median_error_mean), pct(r.median_error_q95), pct(r.coverage_mean), pct(r.coverage_min))).flatten()),
    caption: [Table E.3. Recovery of the twins' known truth per experiment over #n seeds: the median relative error of the estimates, and the share of 95 % intervals that cover the truth.],
    kind: table, supplement: none, numbering: none,
  )
] else [
  The recovery stage was not among this ensemble's stages, so Table E.3 is empty.
]
