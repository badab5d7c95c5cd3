%YAML:1.2
# One body seen by two color cameras (one region modality each) and a depth
# camera registered to the left one; all three constrain one pose.
LoaderColorCamera:
  - name: left_color_camera
    metafile_path: "left_color_camera.yaml"
  - name: right_color_camera
    metafile_path: "right_color_camera.yaml"

LoaderDepthCamera:
  - name: depth_camera
    metafile_path: "depth_camera.yaml"

Body:
  - name: kitchen_scale
    metafile_path: "kitchen_scale.yaml"

ColorHistograms:
  - name: color_histograms

RegionModel:
  - name: region_model
    metafile_path: "region_model.yaml"
    body: kitchen_scale

DepthModel:
  - name: depth_model
    metafile_path: "depth_model.yaml"
    body: kitchen_scale

RegionModality:
  - name: left_region_modality
    body: kitchen_scale
    color_camera: left_color_camera
    region_model: region_model
    use_shared_color_histograms: {color_histograms: color_histograms}
  - name: right_region_modality
    body: kitchen_scale
    color_camera: right_color_camera
    region_model: region_model
    use_shared_color_histograms: {color_histograms: color_histograms}

DepthModality:
  - name: depth_modality
    body: kitchen_scale
    depth_camera: depth_camera
    depth_model: depth_model

Link:
  - name: link
    body: kitchen_scale
    modalities: [left_region_modality, right_region_modality, depth_modality]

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
