// SPDX-License-Identifier: MIT
// Shows or saves a modality's visualization images (private helper).
#ifndef KINETRACK_SRC_MODALITY_VISUALIZATION_H_
#define KINETRACK_SRC_MODALITY_VISUALIZATION_H_

#include <kinetrack/modality/modality.h>

#include <opencv2/core/mat.hpp>
#include <string>

namespace kinetrack::internal {

/// True if windows can be opened (a display server is reachable).
bool HasDisplay();

/// Shows `image` in a window titled `title` if the options ask to display
/// and a display exists (warning once otherwise), and writes it to
/// <save_directory>/<title>_<save_index>.<type> if they ask to save.
void ShowOrSaveImage(const ModalityVisualizationOptions &options,
                     const std::string &title, int save_index,
                     const cv::Mat &image);

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODALITY_VISUALIZATION_H_
