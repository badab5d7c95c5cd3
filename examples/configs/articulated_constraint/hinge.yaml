%YAML:1.2
# The hinge: joint frames coincide except for rotation about their z axes.
constraint_directions: [1, 1, 0, 1, 1, 1]
body12joint1_pose: !!opencv-matrix
  rows: 4
  cols: 4
  dt: d
  data: [ 1, 0., 0., 0.06, 0., 1, 0., 0., 0., 0., 1, 0., 0., 0., 0., 1 ]
body22joint2_pose: !!opencv-matrix
  rows: 4
  cols: 4
  dt: d
  data: [ 1, 0., 0., -0.07, 0., 1, 0., 0., 0., 0., 1, 0., 0., 0., 0., 1 ]
