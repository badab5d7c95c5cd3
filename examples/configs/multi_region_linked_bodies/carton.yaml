%YAML:1.2
geometry_path: "../../../data/objects/milk_carton/milk_carton.obj"
geometry_unit_in_meter: 1.0
geometry_counterclockwise: 1
geometry_enable_culling: 1
region_id: 1
