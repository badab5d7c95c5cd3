// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/image_io.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <utility>
#include <vector>

namespace kinetrack {
namespace fs = std::filesystem;

cv::Mat ReadImage(const fs::path &path) {
  cv::Mat image;
  std::vector<unsigned char> buffer;
  ReadImageInto(path, &image, &buffer);
  return image;
}

namespace {
uint32_t BigEndian(const std::vector<unsigned char> &b, size_t at, int n) {
  uint32_t value = 0;
  for (int i = 0; i < n; ++i) value = (value << 8) | b[at + i];
  return value;
}

// Width and height a PNG or JPEG header declares (0, 0 if not found).
std::pair<uint64_t, uint64_t> DeclaredSize(
    const std::vector<unsigned char> &b) {
  // PNG: signature, then the IHDR chunk with width and height.
  static const unsigned char kPng[8] = {0x89, 'P',  'N',  'G',
                                        0x0D, 0x0A, 0x1A, 0x0A};
  if (b.size() >= 24 && std::equal(kPng, kPng + 8, b.begin()))
    return {BigEndian(b, 16, 4), BigEndian(b, 20, 4)};
  // JPEG: markers from SOI to the first start of frame (SOF0..SOF15 but
  // DHT C4, JPG C8, DAC CC), which holds height and width.
  if (b.size() >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
    size_t at = 2;
    while (at + 9 < b.size()) {
      if (b[at] != 0xFF) {
        ++at;  // not a marker: skip (OpenCV's decoder tolerates it too)
        continue;
      }
      const unsigned char marker = b[at + 1];
      if (marker == 0xFF || marker == 0x00 ||
          (marker >= 0xD0 && marker <= 0xD8)) {
        ++at;
        continue;
      }
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 &&
          marker != 0xC8 && marker != 0xCC)
        return {BigEndian(b, at + 7, 2), BigEndian(b, at + 5, 2)};
      if (marker == 0xDA || marker == 0xD9) break;  // scan data, end
      at += 2 + BigEndian(b, at + 2, 2);
    }
  }
  return {0, 0};
}

// A frame's header can declare any size: a 97-byte JPEG found by
// fuzz/image_fuzzer declares 27285 x 22950 pixels, which OpenCV decodes in
// 2 s and 670 MB (a 16-bit PNG could ask for gigabytes). No camera frame
// or texture needs more than this.
constexpr uint64_t kMaxImagePixels = uint64_t{1} << 27;  // 134 million

// cv::imdecode into an existing image reuses its memory when the size and
// type stay, but leaves it untouched when it finds no decoder or no valid
// header (OpenCV 4.6), so a corrupt frame would silently repeat the
// previous one. Its first and last bytes are set to marks first: an image
// that still holds both was not decoded, or (rarely) decoded to exactly
// those values, which a second decode into fresh memory tells apart.
bool DecodeReusing(const std::vector<unsigned char> &bytes, cv::Mat *image) {
  constexpr unsigned char kFirstMark = 0x5A, kLastMark = 0xA5;
  unsigned char *first = nullptr, *last = nullptr;
  if (!image->empty() && image->isContinuous()) {
    first = image->data;
    last = image->data + image->total() * image->elemSize() - 1;
    *first = kFirstMark;
    *last = kLastMark;
  } else {
    image->release();
  }
  cv::imdecode(bytes, cv::IMREAD_UNCHANGED, image);
  if (image->empty()) return false;
  if (first && image->data == first && *first == kFirstMark &&
      image->data + image->total() * image->elemSize() - 1 == last &&
      *last == kLastMark) {
    cv::Mat fresh = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    if (fresh.empty()) {
      image->release();
      return false;
    }
    *image = fresh;
  }
  return true;
}
}  // namespace

void ReadImageInto(const fs::path &path, cv::Mat *image,
                   std::vector<unsigned char> *buffer) {
  std::error_code error;
  if (fs::exists(path, error) && !fs::is_regular_file(path, error))
    throw Error("expected an image file, found " + DescribeFileType(path), path);
  std::FILE *file = std::fopen(path.c_str(), "rb");
  if (!file) {
    std::error_code error;
    if (!fs::exists(path, error)) throw Error("image file does not exist", path);
    throw Error("image file cannot be opened", path);
  }
  buffer->clear();
  unsigned char chunk[1 << 16];
  size_t n = 0;
  while ((n = std::fread(chunk, 1, sizeof(chunk), file)) > 0)
    buffer->insert(buffer->end(), chunk, chunk + n);
  const bool read_error = std::ferror(file);
  std::fclose(file);
  if (read_error) throw Error("image file cannot be read", path);
  const auto [width, height] = DeclaredSize(*buffer);
  if (width * height > kMaxImagePixels)
    throw Error("its header declares a " + std::to_string(width) + " x " +
                    std::to_string(height) +
                    " image, more than the 134 million pixels kinetrack "
                    "reads (a corrupt file?)",
                path);
  bool decoded = false;
  try {
    decoded = !buffer->empty() && DecodeReusing(*buffer, image);
  } catch (const cv::Exception &exception) {
    throw Error("image cannot be decoded: " + exception.err, path);
  }
  if (!decoded)
    throw Error("image cannot be decoded (corrupt or unsupported format)",
                path);
}

void WriteImage(const fs::path &path, const cv::Mat &image) {
  if (image.empty()) throw Error("refusing to write an empty image", path);
  std::vector<uchar> bytes;
  bool encoded = false;
  try {
    encoded = cv::imencode(path.extension().string(), image, bytes);
  } catch (const cv::Exception &exception) {
    throw Error("image cannot be encoded as '" + path.extension().string() +
                    "': " + exception.err,
                path);
  }
  if (!encoded)
    throw Error(
        "image cannot be encoded as '" + path.extension().string() + "'", path);
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

std::string DescribeImageType(int type) {
  const int depth = CV_MAT_DEPTH(type);
  const int channels = CV_MAT_CN(type);
  const char *depth_name = "unknown depth";
  switch (depth) {
    case CV_8U:
      depth_name = "8-bit unsigned";
      break;
    case CV_8S:
      depth_name = "8-bit signed";
      break;
    case CV_16U:
      depth_name = "16-bit unsigned";
      break;
    case CV_16S:
      depth_name = "16-bit signed";
      break;
    case CV_32S:
      depth_name = "32-bit integer";
      break;
    case CV_32F:
      depth_name = "32-bit float";
      break;
    case CV_64F:
      depth_name = "64-bit float";
      break;
  }
  return std::string(depth_name) + ", " + std::to_string(channels) +
         (channels == 1 ? " channel" : " channels");
}

}  // namespace kinetrack
