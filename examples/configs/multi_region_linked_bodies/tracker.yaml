%YAML:1.2
# One rigid object made of two parts of different colours (a milk carton
# with a calendar fixed to its side), tracked as two bodies, each with its
# own region model and region id: the parts' models know each other
# (fixed_bodies), and a link without free directions joins them. M3T's pen
# demo writes the same object differently: one body for the whole object
# whose modalities use the region models of its sub-bodies (docs/config.md,
# "Multi-region bodies"); kinetrack runs both.
LoaderColorCamera:
  - name: color_camera
    metafile_path: "color_camera.yaml"

Body:
  - name: carton
    metafile_path: "carton.yaml"
  - name: calendar
    metafile_path: "calendar.yaml"

RegionModel:
  - name: carton_region_model
    metafile_path: "carton_region_model.yaml"
    body: carton
    fixed_bodies: [calendar]
  - name: calendar_region_model
    metafile_path: "calendar_region_model.yaml"
    body: calendar
    fixed_bodies: [carton]

RegionModality:
  - name: carton_region_modality
    body: carton
    color_camera: color_camera
    region_model: carton_region_model
  - name: calendar_region_modality
    body: calendar
    color_camera: color_camera
    region_model: calendar_region_model

Link:
  - name: calendar_link
    metafile_path: "calendar_link.yaml"
    body: calendar
    modalities: [calendar_region_modality]
  - name: carton_link
    body: carton
    modalities: [carton_region_modality]
    child_links: [calendar_link]

Optimizer:
  - name: optimizer
    root_link: carton_link

StaticDetector:
  - name: detector
    metafile_path: "detector.yaml"
    optimizer: optimizer

Tracker:
  - name: tracker
    metafile_path: "tracker_options.yaml"
    optimizers: [optimizer]
    detectors: [detector]
