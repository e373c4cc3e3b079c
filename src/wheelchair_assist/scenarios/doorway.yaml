# Through a 1.1 m doorway in a wall, then turn right toward a desk where a person stands.
name: doorway
description: a 1.1 m doorway, then a right turn past a standing person
world:
  walls:
    - name: room_a
      points: [[-4.0, -3.0], [-4.0, 3.0], [0.0, 3.0], [0.0, 0.55]]
    - name: room_a_low
      points: [[0.0, -0.55], [0.0, -3.0], [-4.0, -3.0]]
    - name: room_b
      points: [[0.0, 3.0], [7.0, 3.0], [7.0, -6.0], [0.0, -6.0], [0.0, -3.0]]
  obstacles:
    - name: desk
      points: [[4.5, -4.0], [6.5, -4.0], [6.5, -5.5], [4.5, -5.5]]
people:
  - id: 1
    pose: [3.2, 1.3, -1.9]
  - id: 2
    pose: [5.4, -3.3, -1.57]
chair:
  start: [-3.0, 0.0, 0.0]
  route: [[-3.0, 0.0], [1.2, 0.0], [3.0, -2.4]]
  goal: {pose: [3.0, -2.6, -1.57]}
  goal_tolerance: 0.5
user:
  impairment: right-weak
  min_speed_fraction: 0.6
sim:
  timeout: 50.0
