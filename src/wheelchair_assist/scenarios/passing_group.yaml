# A 5 m hallway; a group of three chats on the right side; a couple walks toward the chair together.
name: passing_group
description: pass a standing group of three and a walking couple in a 5 m hallway
world:
  walls:
    - name: left
      points: [[-2.0, 2.5], [22.0, 2.5]]
    - name: right
      points: [[-2.0, -2.5], [22.0, -2.5]]
    - name: ends
      points: [[-2.0, -2.5], [-2.0, 2.5]]
    - name: far_end
      points: [[22.0, -2.5], [22.0, 2.5]]
people:
  - {id: 1, pose: [9.0, -1.0, 0.0]}
  - {id: 2, pose: [10.4, -0.6, 0.0]}
  - {id: 3, pose: [9.9, -1.9, 0.0]}
  - {id: 4, route: [[20.0, 1.2], [-1.0, 1.2]], speed: 1.0}
  - {id: 5, route: [[20.0, 0.5], [-1.0, 0.5]], speed: 1.0}
groups:
  - {id: 0, members: [1, 2, 3], focus: [9.8, -1.2]}
  - {id: 1, members: [4, 5]}
chair:
  start: [0.0, -0.5, 0.0]
  route: [[0.0, -0.5], [19.0, -0.5]]
  goal_tolerance: 0.5
user:
  impairment: right-weak
sim:
  timeout: 60.0
