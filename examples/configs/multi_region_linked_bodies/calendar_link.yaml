%YAML:1.2
# Rigidly attached: no free directions relative to the carton.
free_directions: [0, 0, 0, 0, 0, 0]
body2joint_pose: !!opencv-matrix
  rows: 4
  cols: 4
  dt: d
  data: [ 1, 0., 0., -0.11, 0., 1, 0., 0., 0., 0., 1, 0., 0., 0., 0., 1 ]
