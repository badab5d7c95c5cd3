%YAML:1.2
# One textured body (a milk carton with a printed label), region (SRT3D),
# depth (ICG) and texture (ICG+: ORB keypoints matched to rendered
# keyframes) modalities fused on an RGB-D camera.
LoaderColorCamera:
  - name: color_camera
    metafile_path: "color_camera.yaml"

LoaderDepthCamera:
  - name: depth_camera
    metafile_path: "depth_camera.yaml"

Body:
  - name: milk_carton
    metafile_path: "milk_carton.yaml"

RendererGeometry:
  - name: renderer_geometry
    bodies: [milk_carton]

FocusedSilhouetteRenderer:
  - name: silhouette_renderer
    renderer_geometry: renderer_geometry
    camera: color_camera
    referenced_bodies: [milk_carton]

RegionModel:
  - name: region_model
    metafile_path: "region_model.yaml"
    body: milk_carton

DepthModel:
  - name: depth_model
    metafile_path: "depth_model.yaml"
    body: milk_carton

RegionModality:
  - name: region_modality
    body: milk_carton
    color_camera: color_camera
    region_model: region_model
    measure_occlusions: {depth_camera: depth_camera}

DepthModality:
  - name: depth_modality
    body: milk_carton
    depth_camera: depth_camera
    depth_model: depth_model

TextureModality:
  - name: texture_modality
    metafile_path: "texture_modality.yaml"
    body: milk_carton
    color_camera: color_camera
    focused_silhouette_renderer: silhouette_renderer
    measure_occlusions: {depth_camera: depth_camera}

Link:
  - name: link
    body: milk_carton
    modalities: [region_modality, depth_modality, texture_modality]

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
