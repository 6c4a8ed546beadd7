// Chapter 2 and Appendix B captions of the roboflapper experiments (the
// stages of pipeline/src/stages/ch2_figures.rs).
#import "/lib/format.typ": num, pct, count, printed, not-computed

// `x` with its sign as a separate operator ("− 0.243", "+ 0.12").
#let signed(x, sig: 3) = {
  if type(x) not in (int, float) { return [\+ #not-computed] }
  if x < 0 [− #num(-x, sig: sig)] else [\+ #num(x, sig: sig)]
}

// A thesis's printed line "0.486 N − 0.243".
#let printed-line(l) = [#printed(l.slope) $N$ #if l.intercept < 0 [− #printed(-l.intercept)] else [\+ #printed(l.intercept)]]

// "5th", "2nd": a filter order as an ordinal.
#let ordinal(n) = {
  let n = int(n)
  let suffix = if calc.rem(calc.quo(n, 10), 10) == 1 { "th" } else {
    ("th", "st", "nd", "rd", "th", "th", "th", "th", "th", "th").at(calc.rem(n, 10))
  }
  str(n) + suffix
}

// Each finding the stage tested, with its verdict on this run, and each one
// it could not test (and why), in the stage's order.
#let found(items) = for f in items {
  if "error" in f [A thesis finding could not be tested on this run (#f.error). ]
  else [Thesis finding (#f.at("where")): “#f.finding” — #if f.holds [holds] else [does not hold] on this run: #f.detail. ]
}

// The Experiment 1 trials left out of the fits.
#let excluded-trials(ex) = if ex.len() == 0 [No trial was excluded.] else [Excluded from the fits: #ex.map(e => [#e.file (#e.status)]).join([; ]).]

// The Experiment 2 configurations left out.
#let excluded-configurations(ex) = if ex.len() == 0 [No configuration was excluded.] else [Excluded: #ex.map(e => [goal $N$ = #printed(e.goal) (#e.status)]).join([; ]).]

#let t95-def = [Time to 95 % of the final amplitude, $hat(t)_95 = -ln(0.05) lambda^(-1) f_r$ in wing strokes (§2.3.3)]

// Figs 2.4b–c: the t̂95(N) fit of one portion, `what` it is plotted against.
#let t95-panel(v, what) = [
  #t95-def, #what.
  #if v.fit != none [Linear fit: $hat(t)_95$ = #num(v.fit.slope) $N$ #signed(v.fit.intercept) (slope 95 % CI [#num(v.fit.ci95.at(0)), #num(v.fit.ci95.at(1))], $R^2$ = #num(v.fit.r_squared), #count(v.trials) trials)] else [No linear fit (#v.fit_error\; #count(v.trials) trials)]\; the thesis reports #printed-line(v.thesis).
  #excluded-trials(v.excluded) #found(v.found)
]

// A Fig 2.7 trend of something against N, with the thesis's claim about
// it (`claim`, `rises`: whether the claim is that it rises with N) judged
// by the sign of the fitted slope where its 95 % interval excludes zero.
#let tradeoff(t, claim, rises) = if t.slope == none [Too few points for a line (#count(t.points))#";" the thesis's “#claim” is not tested on this run.] else [Slope #num(t.slope) per unit $N$ (#count(t.points) points)#";" the thesis's “#claim” #if t.rising == none [is not shown (the slope's 95 % interval includes zero)] else if t.rising == rises [holds] else [does not hold] on this run.]

#let ch2 = (
  "Figure 2.1a": v => [The torques of Eq. 1.26 over a half stroke (the wing moving from $q = -1$ to 1), normalised by the peak aerodynamic torque, at $N$ = #printed(v.n), $gamma$ = #printed(v.gamma) and a parallel spring tuned to resonance ($hat(K) = 1$)#";" the thesis draws the diagram conceptually, after Weis-Fogh (1973), and states none of these values. The inertial torque $-N q$ reaches $plus.minus N$ at the ends of the stroke, which is how $N$ appears on the torque axis. Without a spring the actuator supplies it, and its torque peaks at #num(v.peak_without_spring)#";" with the resonant spring the elastic torque cancels it, leaving the aerodynamic and internal-damping torques, which peak at #num(v.peak_with_spring) ($1 + gamma N$ at mid-stroke).],
  "Figure 2.2a–b": v => [Closed-form response (Eq. 2.8–2.13) of an oscillator forced at its natural frequency from rest to 45°, then stepped to 90°, one panel per quality factor, #v.q_panels.enumerate().map(((i, q)) => [(#"abcdefghij".at(i)) $Q$ = #printed(q)]).join(", ", last: " and ") (the caption's values); dashed: the exponential envelope with $lambda = omega_n \/ (2Q)$. The durations are not stated; ours are 20 periods per portion.],
  "Figure 2.2c": v => [Normalised time to reach a fraction $p$ of the steady amplitude, $hat(t)_p = -ln(1 - p) Q \/ pi$ (Eq. 2.18), against $Q$. The thesis does not list its $p$ values; we draw #v.p_values.map(printed).join(", ", last: " and ").],
  "Table 2.1": v => [The four inertias and three silicone springs of the Chapter 2 roboflapper, as printed. We take the inertias as total inertias $I_t$ (system plus added mass): IA equals the Chapter 1 total inertia of $10.5 times 10^(-4)$ kg m². K1 is printed 0.164 here and 0.163 in Chapter 1.],
  "Table 2.2": v => [Left: Table 2.2 as printed (amplitude zero-to-peak, frequency in Hz); this is what the experiments run. Right: the configuration our implementation of the selection of §2.3.2 picks for each $N$, with $theta_0 = I \/ (Gamma N)$, $f_r$ from Eq. A.15 and $"Re" = overline(U)_"tip" overline(c) \/ nu$. Step 4 of the text is not a rule; we stand in for it with the policy #raw(v.policy) (narrowest Re window holding a survivor for every $N$, then the highest $f_r$). $overline(U)_"tip"$ (#raw(v.tip_speed)) and $nu$ = #num(v.kinematic_viscosity) m²/s are not given in the text. The last column says for each printed row why it is not reproduced: #count(v.policy_rows) of #count(v.rows) rows match our choice, #count(v.amplitude_rows) printed amplitudes and #count(v.frequency_rows) printed frequencies match the formulas ($N = 7$: 36.8° is $N approx 6.93$; $N = 6, 7$: 1.45 Hz is K2 + ID, not the printed K3).],
  "Table 2.3": v => [Weis-Fogh number $N = I \/ (Gamma theta_0)$ of each start-up portion, $theta_0$ from a sine fit to its last #printed(v.fit_last_periods) periods (§2.3.3), as mean ± sample SD over the repeats of each goal $N$, beside the thesis's values. #excluded-trials(v.excluded)],
  "Figure 2.4a": v => [Trial #v.trial (goal $N$ = #printed(v.n_target), #v.spring + #v.inertia, $f$ = #printed(v.f_hz) Hz): servo angle and wing angle (filtered, #ordinal(v.filter_order)-order Butterworth at #printed(v.cutoff_hz) Hz), the peaks of $|theta|$ and the fits $theta_0 (1 - e^(-lambda t))$ with $theta_0$ #if v.fix_theta0 [held at] else [fitted, started from] the sine-fit amplitude of the last #printed(v.fit_last_periods) periods of each portion but its final half period (kept out for the zero-phase filter's edge at the end of the record). After the step the exponential is fitted to the rise above the start-up amplitude (the text does not say how the non-zero initial amplitude is handled). Start-up: $hat(t)_95$ = #num(v.start_t95) strokes, $N$ = #num(v.start_n)\; step: $hat(t)_95$ = #num(v.step_t95) strokes, $N$ = #num(v.step_n).],
  "Figure 2.4b": v => t95-panel(v, [from rest, against $N$ of the start-up amplitude]),
  "Figure 2.4c": v => t95-panel(v, [after the +50 % input step, against the effective $N$ of the post-step amplitude (lower than the goal because the amplitude grows)]),
  "Figure 2.6": v => [Each arrow joins a trial's start-up point ($N$, $hat(t)_95$) to its point after the +50 % input step: $N$ falls as the amplitude grows and the transient gets shorter. #if v.trend != none [Trendline: least squares through all start-up and step points, $hat(t)_95$ = #num(v.trend.slope) $N$ #signed(v.trend.intercept) ($R^2$ = #num(v.trend.r_squared))] else [No trendline (#v.trend_error)]\; the thesis does not say which trendline it drew. #excluded-trials(v.excluded) #found(v.found)],
  "Figure 2.7": v => [The tradeoffs of $N$ from this run's own results. (a) Gain $theta_0 \/ phi_0$ at resonance of the bracketed Chapter 1 curves (Fig. 1.8). #tradeoff(v.amplitude, [higher N means greater flapping amplitude for a given actuator], true) (b) Eq. 2.4, $eta = 1 \/ (1 + 3 pi gamma N \/ 8)$, for $gamma$ = #v.gammas.map(printed).join(", ") (not stated in the thesis). (c) $hat(t)_95$ from rest, Experiment 1 (Fig. 2.4b). #tradeoff(v.response, [lower N also leads to faster response times], true) (d) Sine-fit error with and without cross-flow, Experiment 2 (Fig. 2.5c). #tradeoff(v.perturbed, [lower N means more vulnerability to aerodynamic perturbations], false) (e) $N$ against body mass where a source gives the mass: #v.placed.map(f => [#emph(f.name) ($N$ = #num(f.n, sig: 2), #num(f.mass_ug) μg#";" #f.source)]).join("; ")#";" dashed box: the band $N$ = #printed(v.band.at(0))–#printed(v.band.at(1)) of the thesis. #if v.unplaced.len() > 0 [Not placed, for want of a body mass: #v.unplaced.map(f => [#f.name ($N$ #if f.bound [≤] else [=] #printed(f.n))]).join(", ") (#v.unplaced.map(f => f.source).dedup().join("; ")).] Not drawn, as no public copy was found: #v.missing.map(m => [#m.what (#m.source)]).join("; ").],
  "Figure B.1": v => [Mean start-up $hat(t)_95$ against mean $N$ for each goal $N$, with the sample standard deviation over the repeats as vertical and horizontal error bars (the horizontal spread is the SD of Table 2.3; the text mentions spread in both directions). #excluded-trials(v.excluded) #found(v.found)],
  "Figure 2.5b": v => [Phase plots of the last #printed(v.phase_plot_periods) periods of steady flapping (filtered wing angle and its derivative), pump off (solid) and on (dashed), for goal $N$ = #v.drawn.map(printed).join(", "). Panel (a) of the thesis is a schematic of the jet and is not redrawn. #found(v.found)],
  "Figure 2.5c": v => [RMSE of a sine fit to the last #printed(v.fit_periods) steady periods of the wing angle, divided by the fitted amplitude (§2.3.4), against $N$ of the pump-off amplitude, pump off and on. The offset $C$ of both fits is held at our mean no-flow error, $C$ = #num(v.c) (the thesis holds it at its no-flow error, 0.0076). Fits to the flow points: #if v.inverse != none [$A N^(-1) + C$: $A$ = #num(v.inverse.a), $R^2$ = #num(v.inverse.r_squared, sig: 2) (thesis 0.053, 0.80)] else [no $A N^(-1) + C$ fit (#v.inverse_error)]\; #if v.power != none [$A N^(-B) + C$: $A$ = #num(v.power.a), $B$ = #num(v.power.b), $R^2$ = #num(v.power.r_squared, sig: 2) (thesis 0.073, 1.745, 0.97)] else [no $A N^(-B) + C$ fit (#v.power_error)]. The sine fit has #if v.free_offset [a free] else [no] offset. #excluded-configurations(v.excluded) #found(v.found)],
  "Figure 2.5d": v => [Sine-fit amplitude with the pump on divided by the amplitude with it off, per configuration, against $N$ of the pump-off amplitude. Mean #num(v.mean) (a #pct(v.reduction, sig: 3) reduction; the thesis reports about 16.4 %, a mean at 84 %). #excluded-configurations(v.excluded) #found(v.found)],
)
