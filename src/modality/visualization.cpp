// SPDX-License-Identifier: MIT
#include "visualization.h"

#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/image_io.h>

#include <cstdlib>
#include <mutex>
#include <opencv2/highgui.hpp>

#include "modality_internal.h"

namespace kinetrack {

void OcclusionOptions::Validate() const {
  internal::RequireDistances(
      {{measured_occlusion_radius, "measured_occlusion_radius"},
       {measured_occlusion_threshold, "measured_occlusion_threshold"},
       {modeled_occlusion_radius, "modeled_occlusion_radius"},
       {modeled_occlusion_threshold, "modeled_occlusion_threshold"}});
}

void ModalityVisualizationOptions::Validate() const {
  if (save_visualizations && save_directory.empty())
    throw Error("save_visualizations is set but save_directory is empty", {},
                "save_directory");
  if (save_image_type.empty() || save_image_type.find('.') != std::string::npos)
    throw Error("must be a file extension such as png (no dot), got '" +
                    save_image_type + "'",
                {}, "save_image_type");
}

namespace internal {

bool HasDisplay() {
  const char *x11 = std::getenv("DISPLAY");
  const char *wayland = std::getenv("WAYLAND_DISPLAY");
  return (x11 && *x11) || (wayland && *wayland);
}

void ShowOrSaveImage(const ModalityVisualizationOptions &options,
                     const std::string &title, int save_index,
                     const cv::Mat &image) {
  if (options.display_visualization) {
    if (HasDisplay()) {
      cv::imshow(title, image);
    } else {
      static std::once_flag warned;
      std::call_once(warned, [] {
        KINETRACK_LOG(kWarning)
            << "visualizations are enabled but no display is available; "
               "set save_visualizations to write them to files instead";
      });
    }
  }
  if (options.save_visualizations) {
    WriteImage(
        options.save_directory / (title + "_" + std::to_string(save_index) +
                                  "." + options.save_image_type),
        image);
  }
}

}  // namespace internal
}  // namespace kinetrack
