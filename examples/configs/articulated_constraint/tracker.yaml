%YAML:1.2
# An articulated object of two links: a calendar hinged to a milk carton.
# The calendar's link is free relative to the carton; a Constraint between
# the two links leaves only the hinge's rotation.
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
  - name: calendar_region_model
    metafile_path: "calendar_region_model.yaml"
    body: calendar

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

Constraint:
  - name: hinge
    metafile_path: "hinge.yaml"
    link1: carton_link
    link2: calendar_link

Optimizer:
  - name: optimizer
    root_link: carton_link
    constraints: [hinge]

StaticDetector:
  - name: detector
    metafile_path: "detector.yaml"
    optimizer: optimizer

Tracker:
  - name: tracker
    metafile_path: "tracker_options.yaml"
    optimizers: [optimizer]
    detectors: [detector]
