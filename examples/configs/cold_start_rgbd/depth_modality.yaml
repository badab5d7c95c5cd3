%YAML:1.2
measure_occlusions: 1
