# Crossing a real crowd: the UCY zara01 recording (148 people, 0.4 s frames) replayed around the chair.
# The data stays in ../shared/data/traj/ (found next to an ancestor folder, via --data-dir, or
# $WHEELCHAIR_ASSIST_DATA); its walking groups come from zara01_groups.txt.
name: crowd_zara01
description: cross the zara01 crowd (UCY), replayed
world:
  walls:
    - name: shop_front                 # the building side of the recorded scene
      points: [[-0.5, 12.5], [15.8, 12.5]]
    - name: street_side
      points: [[-0.5, -0.6], [15.8, -0.6]]
replay:
  file: traj/crowds_zara01.txt
  frame_period: 0.04
  start: 40.0
  groups_file: traj/zara01_groups.txt
  region: [-0.5, -0.6, 15.8, 12.5]
chair:
  start: [7.5, 11.5, -1.57]
  route: [[7.5, 11.5], [7.5, 0.6]]
  goal_tolerance: 0.5
user:
  impairment: right-weak
sim:
  timeout: 60.0
  perception_range: 5.6
