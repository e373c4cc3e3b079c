# A 3 m corridor with people walking both ways (looping), the chair driving its length.
name: corridor_two_way
description: a 3 m corridor, six people walking both ways
world:
  walls:
    - name: left
      points: [[-2.0, 1.5], [28.0, 1.5]]
    - name: right
      points: [[-2.0, -1.5], [28.0, -1.5]]
    - name: start_end
      points: [[-2.0, -1.5], [-2.0, 1.5]]
    - name: far_end
      points: [[28.0, -1.5], [28.0, 1.5]]
people:
  - {id: 1, route: [[26.0, 0.6], [0.0, 0.6], [26.0, 0.6]], speed: 1.1, loop: true, speed_jitter: 0.1}
  - {id: 2, route: [[20.0, -0.5], [0.0, -0.5], [20.0, -0.5]], speed: 1.0, loop: true, speed_jitter: 0.1}
  - {id: 3, route: [[14.0, 0.0], [0.0, 0.0], [26.0, 0.0]], speed: 1.2, loop: true, speed_jitter: 0.1}
  - {id: 4, route: [[4.0, -0.8], [26.0, -0.8], [1.0, -0.8]], speed: 0.9, loop: true, speed_jitter: 0.1}
  - {id: 5, route: [[9.0, 0.8], [26.0, 0.8], [1.0, 0.8]], speed: 1.3, loop: true, speed_jitter: 0.1}
  - {id: 6, route: [[24.0, -0.2], [1.0, -0.2], [25.0, -0.2]], speed: 0.8, loop: true, speed_jitter: 0.1}
chair:
  start: [0.0, 0.0, 0.0]
  route: [[0.0, 0.0], [25.0, 0.0]]
  goal_tolerance: 0.5
user:
  impairment: right-weak
sim:
  timeout: 70.0
