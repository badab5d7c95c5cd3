%YAML:1.2
# No start pose, an RGB-D camera: a ColorGlobalDetector finds the body in
# the colour image, with the depth image putting each template match at
# the measured distance and dropping those it contradicts, at the start
# and whenever the body is lost. Region and depth modalities track it; an
# untracked object passes in front.
LoaderColorCamera:
  - name: color_camera
    metafile_path: "color_camera.yaml"

LoaderDepthCamera:
  - name: depth_camera
    metafile_path: "depth_camera.yaml"

Body:
  - name: kitchen_scale
    metafile_path: "kitchen_scale.yaml"

RegionModel:
  - name: region_model
    metafile_path: "region_model.yaml"
    body: kitchen_scale

DepthModel:
  - name: depth_model
    metafile_path: "depth_model.yaml"
    body: kitchen_scale

RegionModality:
  - name: region_modality
    metafile_path: "region_modality.yaml"
    body: kitchen_scale
    color_camera: color_camera
    region_model: region_model
    measure_occlusions: {depth_camera: depth_camera}

DepthModality:
  - name: depth_modality
    metafile_path: "depth_modality.yaml"
    body: kitchen_scale
    depth_camera: depth_camera
    depth_model: depth_model

Link:
  - name: link
    body: kitchen_scale
    modalities: [region_modality, depth_modality]

Optimizer:
  - name: optimizer
    root_link: link

ColorGlobalDetector:
  - name: detector
    metafile_path: "color_detector.yaml"
    optimizer: optimizer
    color_camera: color_camera
    depth_camera: depth_camera

Tracker:
  - name: tracker
    metafile_path: "tracker_options.yaml"
    optimizers: [optimizer]
    detectors: [detector]
