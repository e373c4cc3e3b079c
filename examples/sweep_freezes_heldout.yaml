# The check of examples/sweep_freezes.yaml's candidate on scenes it was not chosen on: the suite's
# generator with seed 2 (a fresh draw of 40 scenes per family, every family), the aligning manoeuvre's
# hold time at the candidate (0.5 s) and at the default before the ninth round (1 s), proposed sharing,
# one trial per scene and point.
#   wheelchair-assist sweep examples/sweep_freezes_heldout.yaml --out results/sweep-freezes-heldout
#   wheelchair-assist sweep-table results/sweep-freezes-heldout --by-family --metrics freeze,success,collisions_caused
name: freezes-heldout
suite: {scenes: 40, seed: 2}
policy: proposed
trials: 1
seed: 0
parameters:
  safety.align_after: [0.5, 1.0]
search: grid
objective:
  minimise: freeze
  subject_to:
    collisions_caused: {max: 0}
front: [freeze, timeout]
