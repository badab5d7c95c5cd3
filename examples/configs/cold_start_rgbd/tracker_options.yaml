%YAML:1.2
n_corr_iterations: 5
n_update_iterations: 2
synchronize_cameras: 1
start_tracking_after_detection: 1
# Found again by the detector whenever the tracking quality says lost.
relocalize: 1
