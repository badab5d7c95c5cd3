%YAML:1.2
load_directory: "sequence/depth"
intrinsics:
  f_u: 650.048
  f_v: 647.183
  pp_x: 324.328
  pp_y: 257.323
  width: 640
  height: 512
depth_scale: 0.001
image_name_pre: ""
load_index: 0
n_leading_zeros: 4
image_name_post: ""
load_image_type: "png"
