# SPDX-License-Identifier: MIT
# One library per layer; a layer links only the layers below it.

set(KINETRACK_OPENMP_TARGET "")
if(KINETRACK_HAVE_OPENMP)
  set(KINETRACK_OPENMP_TARGET OpenMP::OpenMP_CXX)
endif()

kinetrack_add_library(core
  SOURCES core/error.cpp core/logging.cpp core/lie.cpp core/intrinsics.cpp core/text.cpp
  PUBLIC_DEPS Eigen3::Eigen)

kinetrack_add_library(io
  SOURCES io/metafile.cpp io/mesh.cpp io/obj_mesh.cpp io/ply_mesh.cpp io/binary_file.cpp io/image_io.cpp io/pcd_file.cpp
          io/json_file.cpp
  PUBLIC_DEPS kinetrack::core opencv_core
  PRIVATE_DEPS opencv_imgcodecs tinyobjloader::tinyobjloader)
if(KINETRACK_HAVE_ASSIMP)
  target_link_libraries(kinetrack_io PRIVATE assimp::assimp)
endif()

kinetrack_add_library(geometry
  SOURCES geometry/body.cpp
  PUBLIC_DEPS kinetrack::io)

kinetrack_add_library(camera
  SOURCES camera/camera.cpp camera/loader_camera.cpp camera/calibration.cpp
          camera/frame_grabber.cpp camera/video_camera.cpp camera/calibrate.cpp
          camera/openni2_camera.cpp camera/external_camera.cpp
  PUBLIC_DEPS kinetrack::io opencv_imgproc Threads::Threads
  PRIVATE_DEPS opencv_imgcodecs opencv_calib3d opencv_videoio)
kinetrack_use_optional(kinetrack_camera ARUCO opencv_aruco)
if(KINETRACK_HAVE_OPENNI2)
  target_include_directories(kinetrack_camera PRIVATE ${OPENNI2_INCLUDE_DIR})
  target_link_libraries(kinetrack_camera PRIVATE ${OPENNI2_LIBRARY})
  target_compile_definitions(kinetrack_camera PRIVATE KINETRACK_HAVE_OPENNI2=1)
else()
  target_compile_definitions(kinetrack_camera PRIVATE KINETRACK_HAVE_OPENNI2=0)
endif()

set(KINETRACK_GL_TARGETS "")
if(KINETRACK_HAVE_OPENGL)
  set(KINETRACK_GL_TARGETS PkgConfig::EPOXY)
endif()
kinetrack_add_library(render
  SOURCES render/renderer_geometry.cpp render/cpu_raster_backend.cpp
          render/gl_raster_backend.cpp render/renderer.cpp
          render/color_shading.cpp render/synthetic_view.cpp
  PUBLIC_DEPS kinetrack::geometry kinetrack::camera
  PRIVATE_DEPS opencv_imgproc ${KINETRACK_GL_TARGETS} ${KINETRACK_OPENMP_TARGET})

kinetrack_add_library(model
  SOURCES model/model.cpp model/model_internal.cpp model/region_model.cpp model/depth_model.cpp
          model/m3t_model_file.cpp model/model_codec.cpp model/model_pair.cpp
  PUBLIC_DEPS kinetrack::render
  PRIVATE_DEPS opencv_imgproc zstd::libzstd_shared ${KINETRACK_OPENMP_TARGET})
# ClosestView's scan and ViewDirectionIndex's candidates must round their
# dot products alike, also where -march=native offers fused multiply-adds.
set_source_files_properties(model/model.cpp PROPERTIES COMPILE_OPTIONS
  "$<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>")

kinetrack_add_library(modality
  SOURCES modality/color_histograms.cpp modality/visualization.cpp modality/region_modality.cpp
          modality/depth_modality.cpp modality/texture_modality.cpp
  PUBLIC_DEPS kinetrack::model
  PRIVATE_DEPS opencv_imgproc opencv_highgui opencv_features2d ${KINETRACK_OPENMP_TARGET})
if(KINETRACK_HAVE_XFEATURES2D)
  target_link_libraries(kinetrack_modality PRIVATE opencv_xfeatures2d)
  target_compile_definitions(kinetrack_modality PRIVATE KINETRACK_HAVE_XFEATURES2D=1)
endif()

kinetrack_add_library(optim
  SOURCES optim/link.cpp optim/constraint.cpp optim/optimizer.cpp
  PUBLIC_DEPS kinetrack::modality)

kinetrack_add_library(tracker
  SOURCES tracker/detector.cpp tracker/refiner.cpp tracker/viewer.cpp tracker/tracker.cpp
          tracker/pose_io.cpp tracker/depth_global_detector.cpp
          tracker/color_global_detector.cpp tracker/line_matcher.cpp
          tracker/surface_samples.cpp
  PUBLIC_DEPS kinetrack::optim
  PRIVATE_DEPS opencv_calib3d opencv_highgui opencv_imgproc Threads::Threads)
kinetrack_use_optional(kinetrack_tracker SURFACE_MATCHING opencv_surface_matching)

kinetrack_use_optional(kinetrack_tracker RGBD opencv_rgbd)

kinetrack_add_library(config
  SOURCES config/generator.cpp
  PUBLIC_DEPS kinetrack::tracker)

kinetrack_add_library(eval
  SOURCES eval/metrics.cpp eval/rbot_dataset.cpp eval/synth.cpp eval/rbot_evaluator.cpp
          eval/evaluation_result.cpp eval/evaluation_settings.cpp eval/study.cpp
          eval/evaluation_config.cpp eval/evaluation_dataset.cpp eval/bop_dataset.cpp
          eval/opt_dataset.cpp eval/choi_dataset.cpp eval/dataset_internal.cpp
          eval/rtb_dataset.cpp eval/rtb_evaluator.cpp
  PUBLIC_DEPS kinetrack::config
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio ${KINETRACK_OPENMP_TARGET})

# The umbrella target users link: kinetrack::kinetrack.
add_library(kinetrack_umbrella INTERFACE)
add_library(kinetrack::kinetrack ALIAS kinetrack_umbrella)
target_link_libraries(kinetrack_umbrella INTERFACE
  kinetrack::core kinetrack::io kinetrack::geometry kinetrack::camera kinetrack::render
  kinetrack::model kinetrack::modality kinetrack::optim
  kinetrack::tracker kinetrack::config kinetrack::eval)
set_target_properties(kinetrack_umbrella PROPERTIES EXPORT_NAME kinetrack)
install(TARGETS kinetrack_umbrella EXPORT kinetrackTargets)
