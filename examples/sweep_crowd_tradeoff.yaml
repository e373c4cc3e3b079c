# The crowd's trade-off (issue 19): the two settings that hold the chair in a replayed crowd, the
# guard's stop margin (the fast loop) and RiskRRT's risk_max (a plan exists only if some branch stays
# under it), over the suite's 40 crowd scenes (`suite --scenes 40 --seed 1`), proposed sharing, one trial
# per scene and point (the same trial seeds at every point). Does any setting trade the crowd's holds
# (timeouts, freezes) for arrivals without causing contacts?
#   wheelchair-assist sweep examples/sweep_crowd_tradeoff.yaml --out results/sweep-crowd
#   wheelchair-assist sweep-table results/sweep-crowd
name: crowd-tradeoff
suite: {families: [crowd], scenes: 40, seed: 1}
policy: proposed
trials: 1
seed: 0
parameters:
  safety.stop_margin: [0.0, 0.1, 0.3]
  planner.risk_max: [0.2, 0.3, 0.5]
search: grid
objective:
  maximise: success
  subject_to:
    collisions_caused: {max: 0.01}
front: [collisions_caused, timeout]
