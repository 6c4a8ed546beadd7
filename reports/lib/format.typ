// Numbers as a reader sees them in captions: a fixed number of significant
// figures (never a raw float), thousands as plain digits, and a value the
// run did not compute (JSON null, which is how NaN arrives) said in words.

#let not-computed = emph[not computed]

// `x` rounded to `d` decimals, trailing zeros kept ("0.50").
#let fixed(x, d) = {
  if d <= 0 { return str(int(calc.round(x))) }
  let text = str(calc.round(float(x), digits: d))
  let parts = text.split(".")
  let frac = if parts.len() > 1 { parts.at(1) } else { "" }
  parts.at(0) + "." + frac + "0" * calc.max(0, d - frac.len())
}

// The decimal exponent of `x` (10^e <= |x| < 10^(e+1)).
#let exponent(x) = {
  let e = calc.floor(calc.log(calc.abs(x), base: 10))
  // log10 of an exact power of ten may land just below it
  if calc.abs(x) >= calc.pow(10.0, e + 1) { e + 1 } else { e }
}

// `x` to `sig` significant figures, trailing zeros kept ("0.50", "1.20");
// below 0.001 and from a million up as a power of ten ("2.4 × 10⁻¹¹").
#let num(x, sig: 3) = {
  if type(x) not in (int, float) { return not-computed }
  if x == 0 { return [0] }
  let e = exponent(x)
  if calc.abs(x) < 1e-3 or calc.abs(x) >= 1e6 {
    let m = calc.round(x / calc.pow(10.0, e), digits: sig - 1)
    // rounding may carry the mantissa to 10
    if calc.abs(m) >= 10 { m = m / 10; e += 1 }
    return [#fixed(m, sig - 1) × 10#super[#e]]
  }
  let d = sig - 1 - e
  // rounding may carry into the next decade (9.996 to 10.0): one digit fewer
  if calc.abs(calc.round(float(x), digits: calc.max(d, 0))) >= calc.pow(10.0, e + 1) { d -= 1 }
  if d <= 0 {
    let f = calc.pow(10, -d)
    return [#int(calc.round(x / f) * f)]
  }
  [#fixed(x, d)]
}

// A number as the thesis printed it (the digits of its value, as many
// significant figures as it has), in the same notation as `num`.
#let printed(x) = {
  if type(x) not in (int, float) { return not-computed }
  if x == 0 { return [0] }
  let digits = str(calc.abs(float(x))).replace(".", "").trim("0", at: start).trim("0", at: end)
  num(x, sig: calc.max(1, digits.len()))
}

// A fraction as a percentage, `sig` significant figures.
#let pct(x, sig: 2) = if type(x) not in (int, float) { not-computed } else [#num(100 * x, sig: sig) %]

// A count, as an integer.
#let count(n) = if type(n) not in (int, float) { not-computed } else [#int(n)]

// The sentence a caption closes with on a tested finding: chosen by the
// result, never by the thesis's claim.
#let finding-sentence(f) = {
  let why = f.at("untestable", default: none)
  if why != none [This run cannot test the thesis's finding "#f.finding": it #why (here: #f.detail).]
  else if f.holds [This run shows the thesis's finding "#f.finding" (#f.detail).]
  else [This run does not show the thesis's finding "#f.finding" (#f.detail).]
}
