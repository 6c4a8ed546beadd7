// How one thesis figure is laid out: the image, its thesis number and
// caption, a data-source badge and a provenance line.

#import "/captions/captions.typ": captions

// The caption: the figure's template fed with its stage's values, or the
// stage's own words.
#let caption-text(f) = {
  let vars = f.at("vars", default: none)
  if vars == none { return eval(f.caption, mode: "markup") }
  let template = captions.at(f.number, default: none)
  if template == none { panic(f.number + " has caption values but no template in reports/captions/") }
  template(vars)
}

#let chapters = (
  ("1", [Chapter 1 — Dimensional analysis of spring-wing systems]),
  ("2", [Chapter 2 — Energetic and control tradeoffs in spring-wing systems]),
  ("3", [Chapter 3 — Self-excited flapping in asynchronous spring-wings]),
  ("4", [Chapter 4 — Transitions between synchronous and asynchronous flapping]),
  ("A", [Appendix A — Supplementary to Chapter 1]),
  ("B", [Appendix B — Supplementary to Chapter 2]),
  ("C", [Appendix C — Supplementary to Chapter 3]),
  ("D", [Appendix D — Supplementary to Chapter 4]),
  ("R", [Real recordings — data in the rigs' own formats, not figures of the thesis]),
)

#let badge-label(source) = {
  if source.kind == "virtual_lab" {
    ([virtual lab · seed #source.seed], rgb("#D55E00"))
  } else if source.kind == "mixed" {
    ([virtual lab · seed #source.seed and recorded · #source.description], rgb("#CC79A7"))
  } else if source.kind == "recorded" {
    ([recorded · #source.description], rgb("#CC79A7"))
  } else if source.kind == "schematic" {
    ([schematic], rgb("#56B4E9"))
  } else if source.kind == "placeholder" {
    ([not regenerated · #source.original], rgb("#999999"))
  } else if source.kind == "simulation" {
    ([simulation · #source.model], rgb("#0072B2"))
  } else if source.kind == "reconstruction" {
    ([reconstruction · #source.method on #source.data], rgb("#E69F00"))
  } else if source.kind == "literature" {
    ([literature · #source.citation], rgb("#009E73"))
  } else {
    ([analytic · #source.equations], rgb("#555555"))
  }
}

#let badge(source, seed) = {
  let (label, colour) = badge-label(source)
  box(fill: colour.lighten(85%), stroke: 0.5pt + colour, inset: (x: 4pt, y: 2pt), radius: 2pt, text(8pt, fill: colour.darken(30%), label))
}

#let provenance(p) = {
  let pairs = p.inputs.pairs().map(((k, v)) => k + " " + v.slice(0, 10))
  let inputs = if pairs.len() == 0 { "none" } else { pairs.join(", ") }
  text(7pt, fill: luma(100))[stage #raw(p.stage) · key #raw(p.key.slice(0, 12)) · parameters #raw(p.params_digest.slice(0, 10)) · inputs: #inputs]
}

#let body(f) = if f.kind == "table" {
  set text(8.5pt)
  table(
    columns: f.table.header.len(),
    stroke: 0.4pt + luma(180),
    table.header(..f.table.header.map(h => strong(eval(h, mode: "markup")))),
    ..f.table.rows.flatten().map(c => eval(c, mode: "markup")),
  )
} else {
  // as wide as the text allows, but never so tall that the caption and
  // badge leave the page
  layout(size => {
    let wide = image(f.file, width: 0.92 * size.width)
    if measure(wide).height > 15.5cm { image(f.file, height: 15.5cm) } else { wide }
  })
}

// The list of figures shows the number and title; the page, the whole caption.
#let in-outline = state("in-outline", false)
#let flex-caption(long, short) = context if in-outline.get() { short } else { long }

// The web page's figure: the image (or table), its caption, badge,
// provenance and links to the plotted data in the supplement.
#let html-figure(f) = {
  let stage = f.provenance.stage
  let (label, colour) = badge-label(f.source)
  html.elem("section", attrs: (class: "figure", id: stage), {
    if f.kind == "table" { body(f) } else {
      // embedded: the page is one self-contained file
      image(f.file, alt: f.number + " " + f.title)
    }
    html.elem("p", attrs: (class: "caption"))[*#f.number.* #f.title. #caption-text(f)]
    html.elem("p", attrs: (class: "meta"), {
      html.elem("span", attrs: (class: "badge", style: "border-color: " + colour.to-hex() + "; color: " + colour.darken(30%).to-hex()), label)
      [ ]
      provenance(f.provenance)
      // the supplement (`springwing bundle`, run by `make report`) holds each plot's data
      if f.kind != "table" {
        [ · data: ]
        html.elem("a", attrs: (href: "../supplement/figures/" + stage + "/data.csv"))[CSV]
        [, ]
        html.elem("a", attrs: (href: "../supplement/figures/" + stage + "/data.parquet"))[Parquet]
      }
    })
  })
}

#let paged-figure(f, seed) = block(breakable: false, width: 100%)[
  #figure(
    body(f),
    kind: if f.kind == "table" { table } else { image },
    caption: flex-caption([*#f.number.* #f.title. #caption-text(f)], [#f.number #f.title]),
    supplement: none,
    numbering: none,
  )
  #align(center)[#badge(f.source, seed) #h(0.5em) #provenance(f.provenance)]
  #v(0.8em)
]

// A figure, its caption, badge and provenance never split across pages
// (on paper); on the web, one section per figure.
#let thesis-figure(f, seed) = context if target() == "html" { html-figure(f) } else { paged-figure(f, seed) }
