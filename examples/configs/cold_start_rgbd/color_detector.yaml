%YAML:1.2
# The camera's working range: templates are rendered for distances from
# min_distance to max_distance (metres, camera to the body's centre).
min_distance: 0.6
max_distance: 0.9
# Rendered once (about 5-10 s), then read back at every start in ~0.1 s
# (the same file as cold_start_color's: the templates do not depend on the
# depth camera).
template_path: "../models/kitchen_scale_color_templates.bin"
