# intention.behind_angle (issue 19) over the suite's families, proposed sharing: the same points as
# examples/sweep_behind_angle_table1.yaml, on scenes 0-4 of every family (`suite --scenes 5 --seed 1`).
#   wheelchair-assist sweep examples/sweep_behind_angle_suite.yaml --out results/sweep-behind-suite
#   wheelchair-assist sweep-table results/sweep-behind-suite --by-family
name: behind-angle-suite
suite: {scenes: 5, seed: 1}
policy: proposed
trials: 1                     # per scene and point
seed: 0
parameters:
  intention.behind_angle: [1.0, 1.3, 1.5708, 2.0, 3.14159]
search: grid
objective:
  minimise: exertion_per_s
  subject_to:
    collisions_caused: {max: 0}
    success: {min: 0.95}
front: [collisions_caused+encroachments, exertion_per_s]
