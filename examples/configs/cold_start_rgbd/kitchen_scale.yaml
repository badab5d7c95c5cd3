%YAML:1.2
geometry_path: "../../../data/objects/kitchen_scale/kitchen_scale.obj"
geometry_unit_in_meter: 1.0
geometry_counterclockwise: 1
geometry_enable_culling: 1
