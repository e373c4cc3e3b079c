# Help in the turn and the doorways (issue 19): the danger interval's far end d_Amax (beyond it the user
# steers alone) and the turn's yield (a user turning firmly against the plan takes the steering back;
# 0: the paper's eq. 8) over the suite's 40 turn and 40 doorways scenes (`suite --scenes 40 --seed 1`),
# proposed sharing, one trial per scene and point (the same trial seeds at every point). Is any setting's
# exertion per second below the user's alone (examples/sweep_arms.yaml, the same seeds)?
#   wheelchair-assist sweep examples/sweep_help_turn_doorways.yaml --out results/sweep-help
#   wheelchair-assist sweep-table results/sweep-help --by-family
name: help-turn-doorways
suite: {families: [turn, doorways], scenes: 40, seed: 1}
policy: proposed
trials: 1
seed: 0
parameters:
  sharing.d_Amax: [2.0, 3.0, 4.0]
  sharing.yield_turn: [0.0, 0.1, 0.3]
search: grid
objective:
  minimise: exertion_per_s
  subject_to:
    collisions_caused: {max: 0}
    success: {min: 0.95}
front: [encroachments, exertion_per_s]
