# How far from the stick a pre-set goal may be and still be a candidate (intention.behind_angle; issue 19):
# the paper's scene. At 1.0 (reject_angle) the rule is the one tried and reverted (Table I broke); at pi
# (3.14159) no goal is excluded (the code before the rule).
#   wheelchair-assist sweep examples/sweep_behind_angle_table1.yaml --out results/sweep-behind-table1
#   wheelchair-assist sweep-table results/sweep-behind-table1
name: behind-angle-table1
scenarios: [corridor_group]
policy: proposed
trials: 10                    # per point; the same seeds (users) at every point: paired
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
