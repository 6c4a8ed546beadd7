// Chapter 1 captions (the spring bench and the series-elastic sweep).
#import "/lib/format.typ": num, count, printed

// How a caption reports a finding tested on the run's data.
#let verdict(f) = if f.holds [holds] else [does not hold]
#let tested(f) = [#verdict(f) (#f.detail)]
// A difference in % with its sign; a parameter grid's values without float noise.
#let signed(x) = if type(x) in (int, float) and x > 0 [+#num(x, sig: 2)] else [#num(x, sig: 2)]
#let short(x) = str(calc.round(x, digits: 4))
#let values(v) = v.map(short).join(", ")
// Figs 1.6b–c: the paired statistics of measured and simulated curves.
#let matched-stats(v) = if v.stats == none [No experimental curve has a simulated counterpart with a resonance in this run.] else {
  let s = v.stats
  let u = if v.unit == "" [] else [ (#v.unit)]
  [Over #count(s.n) matched curves: RMSE #num(s.rmse)#u, simulation − experiment from #signed(100 * s.min_relative) % to #signed(100 * s.max_relative) % (mean #signed(100 * s.mean_relative) %), R² about the identity #num(s.r_squared_identity).]
}
#let matched-intro = [Each point is one resonance curve (configuration and motor amplitude) measured and simulated with the same parameters and actuation, both analysed by the same code (5th-order polynomial on the 12 points nearest the peak); dashed: identity.]

#let ch1 = (
  "Figure 1.3b–e": v => [
    Bench tests of the silicone torsion springs, from the spring tester's logs. (b) Torque against twist over the analysed cycles of one cyclic test, with the least-squares fit $tau = k theta + c dot(theta) + tau_0$. (c) Static load test: torque at each held twist (mean over the second half of the hold, after relaxation) and the straight-line fit whose slope is the stiffness. (d) Static stiffness against the radius of the spring's cylindrical region with $k = a R^4$ (Eq. A.8, $a$ fitted through the origin; the thesis gives neither the length nor the shear modulus). (e) Structural loss factor $gamma = c omega \/ k$ of each cyclic test, mean ± SD over tests, with the hawkmoth and cockroach values the thesis quotes. (e′, added) The model-selection criterion of §1.3.1: SD of each model's coefficient across tests as % of its mean (viscous $c$ vs structural $gamma$), next to the thesis's values. Gaps we filled: cycles, frequency steps, static angles and holds are our protocol choices (`data/protocols/spring_characterization.toml`); angle and torque are low-passed alike (zero-phase Butterworth) before the fit; coefficients are pooled over all amplitudes and frequencies of a spring. Calibrated: each spring's viscous coefficient is fitted so that the twin's structural SD is the thesis's (11.7, 6, 22.3 %); the viscous SDs are then predictions of that two-part (structural plus viscous) damping. Photo (a) is a separate placeholder. #v.springs.map(s => [#s.spring: $k$ = #num(s.k) N m/rad, $gamma$ = #num(s.gamma) ± #num(s.gamma_sd), CV viscous #num(s.cv_viscous) %, structural #num(s.cv_structural) %]).join([; ]).
  ],
  "Figure 1.4": v => [
    The §1.3.3 / §A.4.3 analysis on one configuration of the Ch1 sweep: k#sub[s] = #num(v.k_s) N m/rad, I#sub[t] = #num(v.i_t * 1e4) × 10⁻⁴ kg m², motor amplitude #num(v.phi0_deg)° — #if v.thesis_example [the thesis's example] else [the nearest present to the thesis's example (31°, 0.416 N m/rad, 10.5 × 10⁻⁴ kg m²)]. (a) Motor (blue) and wing (orange) encoder angles of the curve's lowest tested frequency, the test nearest the fitted resonance and the highest tested frequency over three periods from the start of the analysis window (#num(v.skip_s) s skipped): raw samples (dots), after the zero-phase #count(v.filter_order)th-order Butterworth low-pass at #num(v.cutoff_hz) Hz (lines) and the nonlinear least-squares sine fits (dashed) whose amplitudes give $G_K = theta_0 \/ phi_0$. (b) The resonance curve: G#sub[K] of every test, the 5th-order polynomial fitted to the 12 tests nearest the measured peak, its maximum (peak gain and resonant frequency) and the full width at half the peak gain that gives Q (Eq. 1.16).#v.note (c) G#sub[K] over every amplitude and frequency of the configuration (grey: excluded tests).
  ],
  "Figure 1.5": v => [
    Kinematic gain $G_K = theta_0 \/ phi_0$ (Eq. 1.15) of every trial of the series-elastic sweep, one panel per spring and inertia, against driving frequency and motor amplitude; dashed: the resonant frequency of each amplitude's curve (5th-order polynomial on the 12 points nearest the peak). Solid black: the resonance of the same sweep simulated with the quasi-steady model (Eq. 1.2, Γ = #num(v.drag_coefficient) kg m²) and analysed identically, where the simulated configuration matches. Grey cells are trials excluded by the analysis (the reason is in the data table). Tested on these data: the ridge bending to lower frequency with amplitude #tested(v.ridge)#[;] the peak gain at the lowest amplitude #tested(v.peak).
  ],
  "Figure 1.7": v => [
    Dynamic efficiency η = W#sub[aero]/W#sub[tot] (Eq. 1.21–1.23) of every trial, from torques computed from the measured kinematics (Eq. 1.17–1.20) with each spring's stiffness at the driving frequency and loss factor from its bench tests (Fig. 1.3). The aerodynamic work is the work the spring delivers to the wing less the inertial work (inverse dynamics, T#sub[aero] = T#sub[motor] − I#sub[t] θ̈), not Γ|θ̇|θ̇ with the model's Γ: where the water takes less than the quasi-steady model, the model's aerodynamic work exceeds the motor's and η comes out above 1. The bearings' friction is counted with the water (a fit separating dry friction from quadratic drag read part of the rig's drag as friction), so η is overstated where the wing moves slowly. The rectified actuator work is taken over the motor displacement (integrating over the wing angle, as Eq. 1.23 is printed, gives η < 1 even for a lossless system at resonance). Dashed: the experimental resonance; solid black: the simulated resonance (same model and analysis as Figure 1.5). Tested on these data: η ≤ 1 #tested(v.at_most_one)#[;] η maximal along the resonance curves #tested(v.along_resonance).
  ],
  "Figure 1.8a": v => [
    Q = ω#sub[r]/Δω (Eq. 1.16) with Δω the full width at half maximum of the resonance's power, i.e. where G#sub[K] falls to 1/√2 of its peak (the peak gain from a local linear-oscillator fit, 1/G#sub[K]² quadratic in f², of the tests within 10 % of the largest gain; the crossings interpolated between tests), against N of the test nearest resonance (Eq. 1.6), for the #count(v.curves) resonance curves whose peak lies inside the tested range and whose half-power crossings exist. (The width at half the peak gain, an amplitude, is √3 times wider for a linear oscillator and gives Q/√3; it is kept in the resonance table as `Q_half_maximum`.) #if v.fit != none [Linear fit (Eq. 1.24): c#sub[1] = #num(v.fit.c1) \[#num(v.fit.c1_ci95.at(0)), #num(v.fit.c1_ci95.at(1))\], c#sub[2] = #num(v.fit.c2) \[#num(v.fit.c2_ci95.at(0)), #num(v.fit.c2_ci95.at(1))\] (95 % CI), R² = #num(v.fit.r_squared)] else [Only #count(v.curves) usable curves: too few for the fit of Eq. 1.24, which is not drawn]#[;] the thesis reports c#sub[1] = 0.18 ± 0.01, c#sub[2] = 1.11 ± 0.03. Tested on these data: Q growing linearly with N #tested(v.finding).
  ],
  "Figure 1.8b": v => [
    K̂ = k#sub[s]/(I#sub[t] ω#sub[r]²) at each curve's resonance against N, with the optimal stiffness–damping relation of Eq. 1.25; k#sub[s] is the spring's storage stiffness at f#sub[r] from its bench tests (Fig. 1.3): the silicone is stiffer at the resonance than in a static test, and the static slope puts every point below Eq. 1.25. #if v.eq1_25 != none [Agreement with Eq. 1.25: R² = #num(v.eq1_25.r_squared), RMSE = #num(v.eq1_25.rmse) over #count(v.curves) curves] else [Too few usable curves (#count(v.curves)) to measure the agreement with Eq. 1.25] (thesis: R² = 0.868, RMSE = 0.22). Tested on these data: agreement with Eq. 1.25 #tested(v.finding).
  ],
  "Figure 1.5 (simulation)": v => [
    The simulated counterpart of Fig. 1.5: G#sub[K] of the series spring-wing (Eq. 1.2, Γ = #printed(v.drag) kg m², γ = #printed(v.loss_factor)) simulated for #printed(v.duration_s) s from rest at every grid point of the experiment, sine-fitted over the last #printed(v.window_s) s. Solid black: the resonance of each simulated amplitude curve, found as in the experiment (5th-order polynomial on the 12 points nearest the peak); dashed: the measured resonance. The thesis's caption calls its black line the simulation's peak, §1.5.1 the closed form Eq. 1.25; we draw the simulation.
  ],
  "Figure 1.7 (simulation)": v => [
    The model lines of Fig. 1.7 as full maps: η = W#sub[aero]/W#sub[tot] of the simulated series spring-wing (γ = #printed(v.loss_factor)) with the rectified motor work over the motor's displacement (Eq. 1.21–1.23). Solid black: simulated resonance; dashed: measured resonance.
  ],
  "Figure 1.6a": v => [
    f#sub[n] = √(k#sub[s]/I#sub[t])/2π for each spring and inertia, with k#sub[s] the spring's storage stiffness at f#sub[n] from its bench tests (Fig. 1.3; the silicone is stiffer at a few hertz than in a static test), against the resonant frequency of its lowest-amplitude curve (5th-order polynomial peak); dashed: identity. #if v.stats == none [No configuration has a resonance at its lowest amplitude in this run.] else [Over the #count(v.stats.n) configurations f#sub[n] − f#sub[r] has RMSE #num(v.stats.rmse) Hz and relative differences from #signed(100 * v.stats.min_relative) % to #signed(100 * v.stats.max_relative) %.] The thesis reports "extremely good agreement" and no statistic. Tested on these data: #tested(v.finding).
  ],
  "Figure 1.6b": v => [
    #matched-intro #matched-stats(v) The thesis says the quasi-steady simulation's resonant frequency "agrees well" and gives no statistic.
  ],
  "Figure 1.6c": v => [
    #matched-intro #matched-stats(v) The thesis reports that the simulation over-predicts the gain of every resonance experiment, by at most 20 % at the highest gains, and attributes it to unmodelled Coulomb friction; it gives no other statistic.
  ],
  "Figure 1.10a": v => [
    η = W̃#sub[aero]/W̃#sub[tot] (rectified actuator work) of the non-dimensional series spring-wing (Eq. 1.11–1.12) at steady state, with the drive amplitude iterated until the wing amplitude is 1 so that N is the Weis-Fogh number of the motion (the text does not say how this was done), for γ = #values(v.gammas) (the text names only 0 and 0.1). Solid black: the undamped resonance K̂ = √(1 + 4/N²); dashed: where η is largest across K̂ at each N — our computed stand-in for the thesis's hand-drawn guide lines. Grid: N (#values(v.map_n)), K̂ (#values(v.map_khat)) (start, stop, step; not stated in the text).
  ],
  "Figure 1.10b": v => [
    Solid: η of the simulated non-dimensional series spring-wing on K̂ = √(1 + 4/N²), one line per γ = #values(v.gammas) (top: γ = 0, where η = 1); dashed, same colour: the parallel closed form η = 1/(1 + 3πγN/8) (Eq. 1.30). Black points: the experimental spring-wing's η at each measured resonance (the thesis's inset), drawn on the same axes (#count(v.curves) curves).
  ],
  "Figure 1.10c": v => [
    Sum over the N values of Fig. 1.10b (#count(v.points) per γ; the text does not say which N it summed over) of the squared difference between the simulated series η on its resonance curve and the parallel closed form Eq. 1.30, against γ. Points whose unit-amplitude drive was not found are left out.
  ],
  "Figure 1.9a": v => [
    The torques of Eq. 1.26 over a half stroke of a parallel spring-wing, for N = #printed(v.n), $hat(K)$ = #printed(v.khat), γ = #printed(v.gamma): at resonance the elastic torque cancels the inertial one. The thesis does not state the values of its panel; these are our choice.
  ],
  "Figure 1.9b": v => [
    Dynamic efficiency $eta = 1 \/ (1 + 3 pi gamma N \/ 8)$ (Eq. 1.30) of a parallel elastic spring-wing driven at resonance ($hat(K) = 1$), against the Weis-Fogh number $N$. The top curve is undamped ($gamma = 0$, $eta = 1$); each curve below adds 0.05 to the structural loss factor $gamma$. The thesis does not state the range of $N$; we plot $0 <= N <= 10$.
  ],
)
