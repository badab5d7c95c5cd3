%YAML:1.2
n_corr_iterations: 5
n_update_iterations: 2
synchronize_cameras: 1
start_tracking_after_detection: 1
# The step's poses are the mean of its last 2 correspondence iterations,
# the two at the region modality's finest scale (kinetrack extension; the
# joint poses are averaged too, so the hinge holds).
n_averaged_corr_iterations: 2
