# The freezes (issue 19: standing with the stick pushed over 5 s in at most 1% of trials): how long the
# guard holds the chair before the aligning manoeuvre turns it toward free space (safety.align_after, s;
# null: never), over the suite's 40 scenes of the three families with freezes (turn, crowd, shipped),
# proposed sharing, one trial per scene and point (the same trial seeds at every point; the user alone
# in examples/sweep_arms.yaml).
#   wheelchair-assist sweep examples/sweep_freezes.yaml --out results/sweep-freezes
#   wheelchair-assist sweep-table results/sweep-freezes --by-family --versus none --reference results/sweep-arms
name: freezes
suite: {families: [turn, crowd, shipped], scenes: 40, seed: 1}
policy: proposed
trials: 1
seed: 0
parameters:
  safety.align_after: [0.5, 1.0, 2.0, null]
search: grid
objective:
  minimise: freeze
  subject_to:
    collisions_caused: {max: 0}
front: [freeze, timeout]
