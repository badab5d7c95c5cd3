%YAML:1.2
# One body found without any start pose: a ColorGlobalDetector searches the
# colour image for it at the start and whenever it is lost.
LoaderColorCamera:
  - name: color_camera
    metafile_path: "color_camera.yaml"

Body:
  - name: kitchen_scale
    metafile_path: "kitchen_scale.yaml"

RegionModel:
  - name: region_model
    metafile_path: "region_model.yaml"
    body: kitchen_scale

RegionModality:
  - name: region_modality
    body: kitchen_scale
    color_camera: color_camera
    region_model: region_model

Link:
  - name: link
    body: kitchen_scale
    modalities: [region_modality]

Optimizer:
  - name: optimizer
    root_link: link

ColorGlobalDetector:
  - name: detector
    metafile_path: "color_detector.yaml"
    optimizer: optimizer
    color_camera: color_camera

Tracker:
  - name: tracker
    metafile_path: "tracker_options.yaml"
    optimizers: [optimizer]
    detectors: [detector]
