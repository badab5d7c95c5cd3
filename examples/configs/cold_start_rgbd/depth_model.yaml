%YAML:1.2
model_path: "../models/kitchen_scale_depth_model.bin"
# 4 (M3T's default) gives 2562 views; 3 gives 642 and generates 4x faster.
n_divides: 3
