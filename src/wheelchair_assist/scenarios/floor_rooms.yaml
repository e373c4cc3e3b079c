# A floor of six rooms off a 3 m corridor (issue 9: learning the user's habits). The simulated user
# drives from place to place: three favourite places (the kitchen table, the desk, the sofa) take
# 85% of its trips, seven others share the rest, and now and then it stops on the way for a few
# seconds (a one-off stop). `wheelchair-assist habits` runs sessions of such trips; `run floor_rooms`
# runs the default trip below (the kitchen table to the desk).
#
#   y = 7.5  +---------------+---------------+---------------+
#            |  kitchen (N1) |  study (N2)   |  bedroom (N3) |
#   y = 1.5  +-----+   +-----+-----+   +-----+-----+   +-----+   doors 1.5 m wide at x = 4, 12, 20
#            | entrance      corridor                        |
#   y = -1.5 +-----+   +-----+-----+   +-----+-----+   +-----+
#            | bathroom (S1) |  lounge (S2)  |  dining (S3)  |
#   y = -7.5 +---------------+---------------+---------------+
#            x = 0           8               16              24
name: floor_rooms
description: a floor of six rooms off a corridor; a user who drives to a few favourite places among many
world:
  walls:
    - name: outer
      points: [[0.0, -7.5], [24.0, -7.5], [24.0, 7.5], [0.0, 7.5]]
      closed: true
    - {name: corridor_north_1, points: [[0.0, 1.5], [3.25, 1.5]]}
    - {name: corridor_north_2, points: [[4.75, 1.5], [11.25, 1.5]]}
    - {name: corridor_north_3, points: [[12.75, 1.5], [19.25, 1.5]]}
    - {name: corridor_north_4, points: [[20.75, 1.5], [24.0, 1.5]]}
    - {name: corridor_south_1, points: [[0.0, -1.5], [3.25, -1.5]]}
    - {name: corridor_south_2, points: [[4.75, -1.5], [11.25, -1.5]]}
    - {name: corridor_south_3, points: [[12.75, -1.5], [19.25, -1.5]]}
    - {name: corridor_south_4, points: [[20.75, -1.5], [24.0, -1.5]]}
    - {name: partition_north_a, points: [[8.0, 1.5], [8.0, 7.5]]}
    - {name: partition_north_b, points: [[16.0, 1.5], [16.0, 7.5]]}
    - {name: partition_south_a, points: [[8.0, -1.5], [8.0, -7.5]]}
    - {name: partition_south_b, points: [[16.0, -1.5], [16.0, -7.5]]}
  obstacles:
    - name: kitchen_island
      points: [[5.6, 3.6], [7.0, 3.6], [7.0, 4.6], [5.6, 4.6]]
    - name: coffee_table
      points: [[9.4, -5.0], [10.6, -5.0], [10.6, -4.2], [9.4, -4.2]]
people:
  - id: 1                        # standing in the corridor near its north wall, between two doors
    pose: [8.0, 1.05, 0.0]
  - id: 2                        # walking the corridor to and fro
    route: [[2.0, -0.9], [22.0, -0.9]]
    speed: 0.7
    loop: true
roadmap:
  nodes:
    - {name: c4, at: [4.0, 0.0]}
    - {name: c12, at: [12.0, 0.0]}
    - {name: c20, at: [20.0, 0.0]}
    - {name: n4, at: [4.0, 3.2]}
    - {name: n12, at: [12.0, 3.2]}
    - {name: n20, at: [20.0, 3.2]}
    - {name: s4, at: [4.0, -3.2]}
    - {name: s12, at: [12.0, -3.2]}
    - {name: s20, at: [20.0, -3.2]}
  edges: [[c4, c12], [c12, c20], [c4, n4], [c4, s4], [c12, n12], [c12, s12], [c20, n20], [c20, s20]]
places:                          # pose: where the user parks, heading on arrival; weight: how often it goes there
  - {name: kitchen_table, pose: [2.4, 5.2, 2.246], node: n4, weight: 0.30}
  - {name: desk, pose: [10.4, 5.6, 2.159], node: n12, weight: 0.35}
  - {name: sofa, pose: [12.6, -5.4, -1.305], node: s12, weight: 0.20}
  - {name: entrance, pose: [1.3, 0.0, 3.142], node: c4, weight: 0.03}
  - {name: kitchen_counter, pose: [6.6, 6.3, 0.873], node: n4, weight: 0.02}
  - {name: bookshelf, pose: [14.6, 4.4, 0.432], node: n12, weight: 0.02}
  - {name: bed, pose: [20.4, 5.6, 1.406], node: n20, weight: 0.03}
  - {name: bathroom, pose: [3.0, -5.2, -2.034], node: s4, weight: 0.03}
  - {name: window, pose: [14.8, -3.6, -0.142], node: s12, weight: 0.02}
  - {name: dining, pose: [19.0, -5.2, -2.034], node: s20, weight: 0.02}
trips:
  pause_probability: 0.3         # a third of the trips have a one-off stop on the way
  pause_s: [3.0, 6.0]
  pause_span: [0.25, 0.75]
chair:                           # the default trip (for `run floor_rooms`): the kitchen table to the desk
  start: [2.4, 5.2, -0.94]
  route: [[2.4, 5.2], [4.0, 3.2], [4.0, 0.0], [12.0, 0.0], [12.0, 3.2], [10.4, 5.6]]
  goal_tolerance: 0.25
user:
  impairment: right-weak
  omega_th: -0.2
  speed: [0.5, 0.7]
  min_speed_fraction: 0.4
sim:
  timeout: 100.0
