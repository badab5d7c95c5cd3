%YAML:1.2
# Lines whose measured depth shows something in front of the body are not used.
measured_occlusion_threshold: 0.03
