%YAML:1.2
# One body, region (SRT3D) and depth (ICG) modalities, an RGB-D camera;
# an untracked object passes in front and is recognized in the depth image.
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

StaticDetector:
  - name: detector
    metafile_path: "detector.yaml"
    optimizer: optimizer

Tracker:
  - name: tracker
    metafile_path: "tracker_options.yaml"
    optimizers: [optimizer]
    detectors: [detector]
