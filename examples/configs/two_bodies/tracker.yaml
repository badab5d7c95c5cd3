%YAML:1.2
# Two bodies tracked independently in one color camera; each one's region
# modality knows where the other hides it (focused depth renderers).
LoaderColorCamera:
  - name: color_camera
    metafile_path: "color_camera.yaml"

Body:
  - name: kitchen_scale
    metafile_path: "kitchen_scale.yaml"
  - name: penbox
    metafile_path: "penbox.yaml"

RendererGeometry:
  - name: renderer_geometry
    bodies: [kitchen_scale, penbox]

FocusedBasicDepthRenderer:
  - name: kitchen_scale_depth_renderer
    renderer_geometry: renderer_geometry
    camera: color_camera
    referenced_bodies: [kitchen_scale, penbox]
  - name: penbox_depth_renderer
    renderer_geometry: renderer_geometry
    camera: color_camera
    referenced_bodies: [penbox, kitchen_scale]

RegionModel:
  - name: kitchen_scale_region_model
    metafile_path: "kitchen_scale_region_model.yaml"
    body: kitchen_scale
  - name: penbox_region_model
    metafile_path: "penbox_region_model.yaml"
    body: penbox

RegionModality:
  - name: kitchen_scale_region_modality
    body: kitchen_scale
    color_camera: color_camera
    region_model: kitchen_scale_region_model
    model_occlusions: {focused_depth_renderer: kitchen_scale_depth_renderer}
  - name: penbox_region_modality
    body: penbox
    color_camera: color_camera
    region_model: penbox_region_model
    model_occlusions: {focused_depth_renderer: penbox_depth_renderer}

Link:
  - name: kitchen_scale_link
    body: kitchen_scale
    modalities: [kitchen_scale_region_modality]
  - name: penbox_link
    body: penbox
    modalities: [penbox_region_modality]

Optimizer:
  - name: kitchen_scale_optimizer
    root_link: kitchen_scale_link
  - name: penbox_optimizer
    root_link: penbox_link

StaticDetector:
  - name: kitchen_scale_detector
    metafile_path: "kitchen_scale_detector.yaml"
    optimizer: kitchen_scale_optimizer
  - name: penbox_detector
    metafile_path: "penbox_detector.yaml"
    optimizer: penbox_optimizer

Tracker:
  - name: tracker
    metafile_path: "tracker_options.yaml"
    optimizers: [kitchen_scale_optimizer, penbox_optimizer]
    detectors: [kitchen_scale_detector, penbox_detector]
