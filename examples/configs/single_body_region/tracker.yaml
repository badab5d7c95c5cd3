%YAML:1.2
# One body tracked with the region modality (SRT3D) in one color camera.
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

StaticDetector:
  - name: detector
    metafile_path: "detector.yaml"
    optimizer: optimizer

Tracker:
  - name: tracker
    metafile_path: "tracker_options.yaml"
    optimizers: [optimizer]
    detectors: [detector]
