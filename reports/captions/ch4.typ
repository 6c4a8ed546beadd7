// Chapter 4 captions.
#import "/lib/format.typ": num, pct, count, finding-sentence
#import "tree.typ": tree-note

#let ch4 = (
  "Figure 4.1c": v => [
    Marginal ancestral-state probabilities of synchronous (blue) and asynchronous (vermillion) flight muscle under the #v.model Mk model, drawn as pies at every internal node; tips are coloured by their coded state (split pies: unknown or ambiguous). The ringed node is the crown of Thysanoptera + Hemiptera + Psocodea + Holometabola, where the thesis places the single origin of asynchrony (86 % asynchronous at its Node 200); here its marginal probability of asynchrony is #num(v.p_async, sig: 2). #finding-sentence(v.finding) #tree-note(v.tree)
  ],
  "Figure 4.1c (maps)": v => [
    Distribution of the number of transitions over #count(v.n_maps) stochastic character maps simulated on the #v.model model's ML rates, conditioned on the tips. A single origin (root synchronous, exactly one gain of asynchrony) occurs in #pct(v.p_single_origin) of maps; the thesis reports 86 % on its species-level tree.
    #if v.branch_tips != none [The most frequent branch of a single origin leads to the node above #v.branch_tips (#pct(v.branch_fraction) of maps).]
    #finding-sentence(v.finding)
  ],
  "Figure 4.1d": v => [
    Following §D.1.1: the probability that the putative origin of asynchrony is synchronous is recorded; that node is then constrained to be synchronous and the probability recorded at the next node towards #v.target, and so on (constraints accumulate and the rates are refitted each time; the text does not say whether it did either). The x-axis is minus the node age. The product of the #count(v.steps) probabilities is #num(v.product): #if v.secondary [a descent synchronous all along is the less likely history, so #v.target are most likely secondarily synchronous, as the thesis concludes.] else [a descent synchronous all along is the more likely history (against #num(1 - v.product) for a secondary return), so the procedure does not support the thesis's conclusion that #v.target are secondarily synchronous.]
    #finding-sentence(v.finding) #tree-note(v.tree)
  ],
)
