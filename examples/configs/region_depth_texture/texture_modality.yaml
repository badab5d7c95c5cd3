%YAML:1.2
# ORB keypoints (M3T's default); keep the two newest keyframes.
descriptor_type: 4
n_keyframes: 2
