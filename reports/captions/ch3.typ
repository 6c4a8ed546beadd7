// Chapter 3 captions: the robot experiments of §3.3 (Figs 3.9–3.12c).
#import "/lib/format.typ": num, count, printed, pct, finding-sentence

// The tested findings as one sentence part: “finding”: holds; … (the
// finding's text arrives as a string, so it is printed literally).
#let verdicts(findings) = findings.map(f => [“#f.finding”: #if f.holds [holds] else [does not hold]]).join([; ])

// Trials whose analysis failed (none: nothing is said).
#let failures(failed) = if failed.len() > 0 [ Trials whose analysis failed, shown as gaps: #failed.map(f => [#f.trial (#f.status)]).join([; ]).]

// The regime rule of §3.3.2, which the text describes in words only.
#let regime-rule(r) = [Regimes by our rule (the text describes them in words only): stable when cycles of at least #num(r.min_pp_deg, sig: 1)° peak-to-peak continue into the last quarter of the record at no less than half the earlier mean amplitude; a motion that dies out is borderline (“oscillates for a few periods before decaying”) when its first #count(r.min_cycles) such cycles after the start pulse all keep at least half the first one's amplitude, and no oscillation (the perturbation decays) when it falls below half sooner or fewer than #count(r.min_cycles) such cycles follow the pulse.]

// A semicolon right after an embedded expression ends it (and is
// consumed), so one printed there is written #";".

// The Fig 3.7 grid and run settings, shared by both panels.
#let fig3-7-grid(v) = [Grid of #count(v.n_r3) × #count(v.n_mu) points over $r_3$ = #printed(v.r3.at(0))–#printed(v.r3.at(1)) $omega_n$ and $mu$ = #printed(v.mu.at(0))–#printed(v.mu.at(1))#";" each run starts at $theta$ = #printed(v.theta0) rad at rest and lasts #printed(v.periods) natural periods, measured over the last #pct(v.window) (duration, initial condition, window and tolerances — absolute #num(v.abs_tol, sig: 2), relative #num(v.rel_tol, sig: 2) on the scaled state — are not in the text: our choices). Dashed: the Hopf boundary Eq. 3.31 in $mu$ units and $mu$ = 0 (Eq. 3.30); its $r_3$ = 0 intercept is negative ($mu$ = −26.4), Eq. 3.32 prints it positive. +: the bumblebee point $r_3$ = #printed(v.bumblebee.at(0)) $omega_n$, $mu$ = #printed(v.bumblebee.at(1)).]

// What the dSA figures of §3.2 leave unstated.
#let gaps = [The thesis does not state the gains $K_2$–$K_4$ or the final tension; we use unit gains and zero offset.]

#let ch3 = (
  "Figure 3.3": v => [
    Tension after a step stretch (Eq. 3.1–3.2) with $r_3$ = #printed(v.r3) s#super[−1], $psi$ = #printed(v.psi), $kappa$ = #printed(v.kappa), with and without the phase-2 term. #gaps
  ],
  "Figure 3.4": v => [
    Nyquist plots of the dynamic modulus (storage against loss) of the dSA transfer function (Eq. 3.10–3.15) over #printed(v.f_min_hz)–#printed(v.f_max_hz) Hz with $r_3$ = #printed(v.r3) s#super[−1] (the caption's "$r_1$ = 100 Hz" read as $r_3 = 2 pi dot 100$ s#super[−1]), $psi$ = #printed(v.psi), $kappa$ = #printed(v.kappa). (b) $K_2 = K_3 = K_4 = 1$: the loss modulus changes sign at #v.crossings_hz.map(f => [#num(f) Hz]).join(" and "), between $r_4$ and $r_3$ and between $r_3$ and $r_2$#";" between the crossings it is negative and the muscle does net positive work. (c) The same for $K_2$ = #v.k2.map(k => [#printed(k.k2) (#count(k.crossings) #if k.crossings == 1 [crossing] else [crossings])]).join(", ") over the plotted range. Panel (a) of the thesis, Glasheen et al.'s fly-muscle moduli (0.5–650 Hz), is not drawn: those data are not in data/literature/. #gaps
  ],
  "Figure 3.5": v => [
    Work per cycle (Eq. 3.18) and cycle-averaged power (Eq. 3.19) of the dSA muscle (Eq. 3.10, unit gains, unit strain amplitude) against frequency, one row per panel of the thesis. (b) $r_3 = 2 pi times$ #v.r3_compare_hz.map(printed).join(" and ") Hz (the wingbeat frequencies of _Drosophila_ and _Lethocerus_), $psi$ = #printed(v.psi), $kappa$ = #printed(v.kappa): power (left), peaking at #v.peak_power_hz.map(f => [#num(f) Hz]).join(" and "), and work (right). (c) With $r_3$ = #printed(v.r3) s#super[−1]: work for $mu$ = #v.mu.map(printed).join(", ") (left), which $mu$ scales uniformly, and power for $r_3$ = #v.r3_scaled.map(printed).join(", ") s#super[−1] (right), which $r_3$ scales in magnitude and frequency alike. (d) Left: work at $kappa$ = #printed(v.kappa) for $psi$ = #v.bands.map(b => [#printed(b.psi) (positive between #if b.band != none [#num(b.band.at(0)) and #num(b.band.at(1)) $r_3$] else [no frequencies])]).join(", "). Right: work for $kappa$ = #v.kappa_values.map(printed).join(", ") at $psi$ = #v.psi_pair.map(printed).join(" (solid) and ") (dashed)#";" the positive band closes #v.critical.map(c => if c.kappa != none [at $kappa$ = #num(c.kappa) for $psi$ = #printed(c.psi)] else [nowhere below $kappa$ = 1 for $psi$ = #printed(c.psi)]).join(" and "). Panel (a) of the thesis, Glasheen et al.'s measured power of _Lethocerus_ and _Drosophila_ muscle, is not drawn: those data are not in data/literature/. The $mu$, $r_3$, $psi$ and $kappa$ values swept and the strain amplitude are not stated; ours are choices. #gaps
  ],
  "Figure 3.6": v => [
    Work per cycle (solid, Eq. 3.18) and cycle-averaged power (dashed, Eq. 3.19) done by the dSA muscle (Eq. 3.10 with phase 2) on a unit sinusoidal strain, against $omega\/r_3$, for $K_2$ = #v.k2.map(printed).join([, ]) with $K_3 = K_4 = 1$, $psi$ = #printed(v.psi), $kappa$ = #printed(v.kappa), $mu$ = 1. Work and power are each divided by their largest positive value over all curves. The text gives neither the $K_2$ values nor the strain amplitude; we chose them. A large $K_2$ leaves no positive work; $K_2$ = 0 removes the upper crossover. The crossovers and the frequency of greatest work are in the stage's metrics.
  ],
  "Figure 3.7a": v => [
    Peak-to-peak wing amplitude of the asynchronous spring-wing (Eq. 3.25, Table 3.1, $kappa$ = 0.1, $L$ = 4 mm), saturated at 180° as in the thesis; 0 where oscillations die out. #fig3-7-grid(v) #v.findings.map(finding-sentence).join([ ])
  ],
  "Figure 3.7b": v => [
    Oscillation frequency (upward zero crossings in the window) of the asynchronous spring-wing (Eq. 3.25, Table 3.1, $kappa$ = 0.1, $L$ = 4 mm); grey where the wing comes to rest. #fig3-7-grid(v) #v.findings.map(finding-sentence).join([ ])
  ],
  "Figure 3.9": v => [
    dSA-controlled roboflapper ($k$ = 0.416 N m/rad, $I$ = 1.96 × 10#super[−3] kg m², $r_3$ = 35 s#super[−1], $kappa$ = 0.5), started by a 0.1 N m, 0.1 s torque pulse. (a) one trial of each regime; (b, c) steady peak-to-peak amplitude and frequency (from peak spacing, last quarter of each run) against $mu$ for the stable runs. #regime-rule(v.rule) Outcomes: #v.outcomes.map(o => [$mu$ = #num(o.mu): #o.regime]).join([, ]). The $mu$ levels, pulse and durations are our choices (the thesis gives none).
    #if v.trend != none [Linear trends: amplitude #num(v.trend.amplitude_slope)° per unit $mu$ ($R^2$ = #num(v.trend.r_squared, sig: 2)), frequency #num(v.trend.frequency_slope) Hz per unit $mu$.]
    Tested findings: #verdicts(v.findings).#failures(v.failed)
  ],
  "Figure 3.10": v => [
    (a) dSA roboflapper ($mu$ = 5) with mass added to the inertia plate at $t^*$ (angular momentum conserved): wing angle, and each cycle's peak-to-peak amplitude and frequency; (b) steady amplitude, frequency and their product at each inertia of the sweep (same $mu$, $r_3$, $kappa$). Inertias, added mass, $mu$ and $t^*$ are not in the thesis and were chosen (see the protocol).
    #if v.step != none [Before $t^*$: #num(v.step.before_pp)° at #num(v.step.before_f) Hz; after: #num(v.step.after_pp)° at #num(v.step.after_f) Hz; amplitude × frequency changes by a factor #num(v.step.ratio).]
    #if v.product != none { if v.product.n > 1 [Across the #count(v.product.n) inertias the product amplitude × frequency is #num(v.product.mean) ± #num(v.product.sd, sig: 2) deg Hz (mean ± sd).] else [At the one inertia of the sweep the product amplitude × frequency is #num(v.product.mean) deg Hz (one value: no spread).] }
    Tested findings: #verdicts(v.findings).#failures(v.failed)
  ],
  "Figure 3.11": v => [
    Wing angle of the dSA roboflapper ($mu$ = 5) whose post meets a rigid stop slid in at +20° behind it after $t^*$ (so the spring holds it against the stop), until the stop is removed and the released wing restarts; grey: the synchronous drive (0.1 N m at 2.3 Hz) against the same stop. The protocol (data/protocols/ch3_collision.toml) gives the obstacle and its timing. Stop time = first time after $t^*$ from which the wing stays within 1° over every half-period window until the stop is removed, in periods of the oscillation before $t^*$.
    #v.runs.map(r => [#if r.synchronous [synchronous forcing] else [dSA]: #if r.never_stops [does not stop while the obstacle is in place] else if r.stop_periods == none [stop time not measured (no steady oscillation before the collision)] else [stops #num(r.stop_periods) periods after the collision]#";" before #num(r.before_pp)° at #num(r.before_f) Hz, after the restart #num(r.after_pp)° at #num(r.after_f) Hz]).join([; ])#";" tested findings: #verdicts(v.findings). Obstacle, timings and the synchronous drive are our choices (not in the thesis).#failures(v.failed)
  ],
  "Figure 3.12c": v => [
    Robobee wing under dSA control (Table D.3 rig, $r_3$ = 2π·225 rad/s, $kappa$ = 0.5) perturbed by a vortex ring at 0.3 s; wing angle from the displacement sensor through the controller's linearised calibration and the transmission ratio. $mu$ values are our choices around the scaled Eq 3.31 threshold.
    #v.runs.map(r => [#r.trial: #r.regime, #if r.pp != none and r.f != none [#num(r.pp)° peak-to-peak at #num(r.f) Hz] else [no steady oscillation to measure]]).join([; ]).
    #regime-rule(v.rule)#failures(v.failed)
  ],

  // The Chapter 4 and Appendix D experiments on the same roboflapper.
  "Figure 4.3e–f": v => [
    Roboflapper (Table D.2) under the combined law $K_r F_s sin(2 pi f_s t) - (1 - K_r) A dot "dSA"(dot(theta))$, one 30 s trial per cell of the #count(v.n_kr)×#count(v.n_t0) grid ($K_r$ linear, $t_0\/T_n$ log-spaced; spacing and gains are our choices, see the protocol). Per cell, from the last #num(v.window_s, sig: 2) s: (e) cycle-averaged power ∮τ dθ over the whole cycles divided by their duration (τ = commanded torque), (f) FFT-peak frequency over $f_s$. Grey cells: no oscillation (fewer than #count(v.rule.min_cycles) cycles of ≥ #num(v.rule.min_pp_deg, sig: 1)° peak-to-peak in the window: #count(v.no_oscillation) cells) or failed analysis (#count(v.failed) cells, reasons in the data table). At $K_r$ = 0 #if v.kr0_max != none [the largest oscillating $t_0\/T_n$ is #num(v.kr0_max)] else [no cell oscillates] (thesis: oscillation fails above ≈ 0.3 “due to system friction”; the unmeasured friction is calibrated on that observation and the unstated asynchronous gain is force-tuned so that the best $K_r$ = 0 amplitude equals the $K_r$ = 1 one, App D.1.5; see the protocol). Tested findings: #verdicts(v.findings).
  ],
  "Figure 4.6": v => [
    Roboflapper with $K_r$ ramped between 0 (asynchronous) and 1 (synchronous) while running, one row per $f_s\/f_a$: wing angle with the $K_r$ schedule (dashed, scaled), and each cycle's peak-to-peak amplitude and frequency (5-cycle moving mean) with $f_s$. $f_a$ = 3.2 Hz nominal; holds and ramps of 3 s; $t_0\/T_n$, the asynchronous gain and $F_s$ come from the virtual experimenter's calibration to a free 106° at 3.2 Hz (data/protocols/ch4_transitions.toml), as the thesis's experimenter set them. Tested findings: #verdicts(v.findings).#failures(v.failed)
  ],
  "Figure D.5": v => [
    Roboflapper under full asynchronous forcing plus $F_s^* sin(2 pi f_s t)$, three forcing levels. (b) emergent frequency (peak of the Hann-windowed spectrum of the wing angle over the second half of each run) against $f_s$; entrained band (periodic, the cycle frequencies' coefficient of variation below #num(v.periodic_cv, sig: 2), at $|f\/f_s - 1| <=$ #num(v.entrain_tol, sig: 2), and keeping phase with the drive, at most #num(v.lock_slip_cycles, sig: 2) cycles gained or lost on it over the window: our thresholds): #v.levels.map(l => [$F_s^*\/F_s$ = #num(l.level, sig: 2): #if l.bands.len() == 0 [no entrained point] else { l.bands.map(b => [#num(b.at(0), sig: 4)–#num(b.at(1), sig: 4) Hz]).join([, ]) }]).join([; ]). (c) amplitude fluctuation, the sd of the cycles' peak-to-peak angles. Run length, $f_s$ spacing and analysis window are not in the thesis and are our choices. The trace panel (a) is not drawn. Tested findings: #verdicts(v.findings).#failures(v.failed)
  ],
)
