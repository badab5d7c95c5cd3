%YAML:1.2
# Free in all directions; the constraint below makes it a hinge.
free_directions: [1, 1, 1, 1, 1, 1]
body2joint_pose: !!opencv-matrix
  rows: 4
  cols: 4
  dt: d
  data: [ 1, 0., 0., -0.13, 0., 1, 0., 0., 0., 0., 1, 0., 0., 0., 0., 1 ]
