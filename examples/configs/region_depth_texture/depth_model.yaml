%YAML:1.2
model_path: "../models/milk_carton_depth_model.bin"
n_divides: 3
