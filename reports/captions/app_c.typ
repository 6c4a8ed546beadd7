// Appendix C captions (and Fig 4.2d, which reads the same fits): the Eq C.1
// fits to Molloy et al.'s (1987) stretch-hold curves (pipeline/src/stages/app_c.rs).
#import "/lib/format.typ": num

#let thesis-fits = [The thesis reports GF (waterbug) $R^2$ = 0.998, RMSE = 2.4; CF $R^2$ = 0.964, RMSE = 4.8; HF $R^2$ = 0.948, RMSE = 4.6; FF $R^2$ = 0.993, RMSE = 0.26.]

// the offset c sets the curve's asymptote, so it may not exceed the tension
// the hold ends at (§C.1.2; a negative last tension bounds c by 0)
#let c-bound(v) = if v.c_below_last [, the offset $c$ at most the last digitised tension (it sets the asymptote the hold relaxes to; §C.1.2)] else []

#let app-c = (
  "Figure C.2": v => if v.fits.len() == 0 [Eq. C.1 fits to digitised stretch-hold curves: not drawn, because #v.missing. The fit itself (bounded nonlinear least squares with 95 % confidence intervals; $kappa$ < #num(v.kappa_max, sig: 2)#c-bound(v), phase 2 optional) is tested on synthetic curves of known parameters. #thesis-fits] else [Digitised stretch-hold tension (points) and the bounded Eq. C.1 fit (line): $K_2 e^(-r_2 t) + K_3 (1 - e^(-r_3 t)) + K_4 e^(-r_4 t) + c$, all parameters positive, $kappa = r_4 \/ r_3$ < #num(v.kappa_max, sig: 2)#c-bound(v). #v.fits.map(f => [#f.name: $R^2$ = #num(f.r_squared), RMSE = #num(f.rmse)]).join([; ]). #thesis-fits],
  "Figure C.3": v => if not v.drawn [Fit parameters with 95 % confidence intervals: not drawn, because #v.missing.] else [Each parameter of the Eq. C.1 fits of Fig. C.2 (points) with its 95 % confidence interval (bars), insects in the order listed (the thesis orders them as Molloy did: decreasing size, increasing wingbeat frequency). $lambda = r_2 \/ r_3$ has no interval. The thesis reports $lambda > 1$ (phase 2 ten or more times faster than phase 3) and $kappa < 0.2$.],
  "Figure 4.2d": v => [The _M. sexta_ $r_3$ of the per-individual Eq. D.2 fits of Fig. 4.2 (mean ± SD, #num(v.r3, sig: 4) ± #num(v.sd, sig: 3) s#super[−1]\; thesis 123.4 ± 52.6 s#super[−1]) at its 25 Hz wingbeat. #if v.literature [The Molloy points are the $r_3$ of our Eq. C.1 fits at the listed wingbeat frequencies; Molloy's temperature scaling (their Eq. 2–3) is not given in the thesis and is not applied, and their regression line is not drawn.] else [Not drawn: the Molloy et al. (1987) Hemiptera, Diptera and Hymenoptera $r_3$ values and their regression line, which are not in data/literature/ (the thesis neither tabulates them nor gives Molloy's temperature-scaling Eq. 2–3).] Literature: #v.citation.],
)
