# The paper's experiment (DESIGN 10, paper VI-A, Fig. 8): follow a corridor, turn right into a hallway
# past a person standing near the corner, and join a group of three at its meeting point.
# The corridor runs along +x (2.4 m wide); the hallway (4 m wide) goes down (-y) from its end.
name: corridor_group
description: corridor, right turn past a standing person, join a group at its meeting point
world:
  walls:
    - name: corridor_left          # the corridor's left wall, continued as the hallway's far wall
      points: [[-2.0, 1.2], [12.0, 1.2], [12.0, -12.0]]
    - name: corridor_right         # the corridor's right wall, turning down at the inner corner
      points: [[-2.0, -1.2], [8.0, -1.2], [8.0, -12.0]]
    - name: corridor_back
      points: [[-2.0, -1.2], [-2.0, 1.2]]
    - name: hallway_end
      points: [[8.0, -12.0], [12.0, -12.0]]
people:
  - id: 1                          # standing near the corner, looking into the corridor
    pose: [11.0, -2.6, 2.4]
  - id: 2
    pose: [9.2, -8.4, 0.0]
  - id: 3
    pose: [10.9, -8.0, 0.0]
  - id: 4
    pose: [10.1, -9.5, 0.0]
groups:
  - id: 0
    members: [2, 3, 4]
    focus: [10.05, -8.6]           # the members turn to face it
chair:
  start: [0.0, 0.0, 0.0]
  route: [[0.0, 0.0], [9.8, 0.0], [9.8, -5.0]]
  goal:
    meeting_point: 0               # the group's meeting point (largest gap between members) ...
    standoff: 0.9                  # ... pulled back 0.9 m so that a waiting chair stays outside the space
  goal_tolerance: 0.6
goals:                             # what the assistant is told: the same point (its pre-set goal X_1)
  - meeting_point: 0
    standoff: 0.9
assistant:
  intention:
    # The paper's simulation prior max(0, 1 - d / 3) was set for its smaller world; here the meeting
    # point is 7 m from the corner, so the prior's range is scaled to reach it from the corner.
    prior_range: 8.0
user:
  impairment: right-weak
  omega_th: -0.1
  # A powered chair's indoor pace, a little faster than the planner's cautious 0.5 m/s among people.
  speed: [0.6, 0.8]
  lookahead: [0.9, 1.1]
  noise: [0.0, 0.05]
  min_speed_fraction: 0.6
sim:
  timeout: 80.0
