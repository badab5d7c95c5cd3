// SPDX-License-Identifier: MIT
// Image files with clear errors.
#ifndef KINETRACK_IO_IMAGE_IO_H_
#define KINETRACK_IO_IMAGE_IO_H_

#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace kinetrack {

/// Reads an image unchanged (bit depth and channels as stored). Throws Error
/// naming the file if it does not exist or cannot be decoded.
cv::Mat ReadImage(const std::filesystem::path &path);

/// The same, decoding into `image` (reused when the size and type stay, as
/// for the frames of a sequence) through the file bytes in `buffer`, so
/// that reading a sequence allocates nothing per frame.
void ReadImageInto(const std::filesystem::path &path, cv::Mat *image,
                   std::vector<unsigned char> *buffer);

/// Encodes by the file's extension and writes atomically. Throws Error.
void WriteImage(const std::filesystem::path &path, const cv::Mat &image);

/// "8-bit, 3 channels" style description of a cv::Mat type, for messages.
std::string DescribeImageType(int type);

}  // namespace kinetrack

#endif  // KINETRACK_IO_IMAGE_IO_H_
