# The reference arms of examples/sweep_crowd_tradeoff.yaml, examples/sweep_help_turn_doorways.yaml and
# examples/sweep_freezes.yaml:
# the same scenes and trial seeds driven by the user alone (none) and under the other policies at their
# defaults, so that every point of those sweeps has its paired `none`.
#   wheelchair-assist sweep examples/sweep_arms.yaml --out results/sweep-arms
#   wheelchair-assist sweep-table results/sweep-arms --by-family
name: arms
suite: {families: [turn, doorways, crowd, shipped], scenes: 40, seed: 1}
policy: none
trials: 1
seed: 0
parameters:
  sharing.policy: [none, uniform, confidence]
search: grid
objective:
  minimise: exertion_per_s
front: [encroachments, exertion_per_s]
