// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/pcd_file.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace kinetrack {

namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  size_t offset = 0;  // bytes into a point (interleaved layouts)
};

struct PcdHeader {
  std::vector<PcdField> fields;
  int width = -1, height = -1;
  long points = -1;
  std::string data;
  size_t point_size = 0;
  size_t data_start = 0;  // byte offset of the data in the file
};

// LZF decompression (the format PCL's binary_compressed uses): a control
// byte below 32 starts a run of ctrl + 1 literal bytes; otherwise its top
// three bits (7: plus the next byte) + 2 give the length of a copy from
// (low five bits << 8 | next byte) + 1 bytes back.
bool DecompressLzf(const unsigned char *in, size_t in_size, unsigned char *out,
                   size_t out_size) {
  size_t ip = 0, op = 0;
  while (ip < in_size) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const size_t length = ctrl + 1;
      if (ip + length > in_size || op + length > out_size) return false;
      std::memcpy(out + op, in + ip, length);
      ip += length;
      op += length;
    } else {
      size_t length = ctrl >> 5;
      if (length == 7) {
        if (ip >= in_size) return false;
        length += in[ip++];
      }
      if (ip >= in_size) return false;
      const size_t back = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
      length += 2;
      if (back > op || op + length > out_size) return false;
      for (size_t k = 0; k < length; ++k, ++op) out[op] = out[op - back];
    }
  }
  return op == out_size;
}

PcdHeader ParseHeader(const std::string &bytes, const fs::path &path) {
  PcdHeader header;
  size_t position = 0;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  std::vector<std::string> names;
  int line_number = 0;
  while (position < bytes.size()) {
    const size_t end = bytes.find('\n', position);
    const std::string line =
        bytes.substr(position, end == std::string::npos ? std::string::npos
                                                        : end - position);
    position = end == std::string::npos ? bytes.size() : end + 1;
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string key;
    in >> key;
    const auto fail = [&](const std::string &what) {
      throw Error("line " + std::to_string(line_number) + ": " + what, path,
                  key);
    };
    if (key == "VERSION") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      for (std::string name; in >> name;) names.push_back(name);
    } else if (key == "SIZE") {
      for (int v; in >> v;) sizes.push_back(v);
    } else if (key == "TYPE") {
      for (std::string t; in >> t;) types.push_back(t.empty() ? '?' : t[0]);
    } else if (key == "COUNT") {
      for (int v; in >> v;) counts.push_back(v);
    } else if (key == "WIDTH") {
      if (!(in >> header.width) || header.width <= 0)
        fail("expected a positive width");
    } else if (key == "HEIGHT") {
      if (!(in >> header.height) || header.height <= 0)
        fail("expected a positive height");
    } else if (key == "POINTS") {
      if (!(in >> header.points) || header.points < 0)
        fail("expected a point count");
    } else if (key == "VIEWPOINT") {
      continue;
    } else if (key == "DATA") {
      in >> header.data;
      header.data_start = position;
      break;
    } else {
      fail("unknown header key '" + key + "'");
    }
  }
  if (header.data.empty())
    throw Error("no DATA line: not a PCD file", path, "DATA");
  if (header.data != "ascii" && header.data != "binary" &&
      header.data != "binary_compressed")
    throw Error("DATA '" + header.data +
                    "' (expected ascii, binary or binary_compressed)",
                path, "DATA");
  if (names.empty()) throw Error("no fields", path, "FIELDS");
  if (counts.empty()) counts.assign(names.size(), 1);
  if (sizes.size() != names.size() || types.size() != names.size() ||
      counts.size() != names.size())
    throw Error("FIELDS, SIZE, TYPE and COUNT name " +
                    std::to_string(names.size()) + ", " +
                    std::to_string(sizes.size()) + ", " +
                    std::to_string(types.size()) + " and " +
                    std::to_string(counts.size()) + " fields",
                path, "SIZE");
  if (header.width <= 0 || header.height <= 0)
    throw Error("WIDTH and HEIGHT are required", path, "WIDTH");
  if (header.height == 1)
    throw Error("an unorganized cloud (HEIGHT 1): no image to read from it",
                path, "HEIGHT");
  if (header.points >= 0 &&
      header.points != static_cast<long>(header.width) * header.height)
    throw Error(
        "POINTS " + std::to_string(header.points) + " is not WIDTH x HEIGHT",
        path, "POINTS");
  if (static_cast<long>(header.width) * header.height > (1L << 26))
    throw Error("more than 2^26 points", path, "WIDTH");
  for (size_t i = 0; i < names.size(); ++i) {
    PcdField field;
    field.name = names[i];
    field.size = sizes[i];
    field.type = types[i];
    field.count = counts[i];
    const bool known =
        (field.type == 'F' && (field.size == 4 || field.size == 8)) ||
        ((field.type == 'U' || field.type == 'I') &&
         (field.size == 1 || field.size == 2 || field.size == 4 ||
          field.size == 8));
    if (!known || field.count < 1 || field.count > 1 << 16)
      throw Error("field '" + field.name + "': unknown type " +
                      std::string(1, field.type) + std::to_string(field.size) +
                      " x " + std::to_string(field.count),
                  path, "TYPE");
    field.offset = header.point_size;
    header.point_size += static_cast<size_t>(field.size) * field.count;
    header.fields.push_back(field);
  }
  return header;
}

double ReadNumber(const unsigned char *p, const PcdField &field) {
  switch (field.type) {
    case 'F':
      if (field.size == 4) {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      } else {
        double v;
        std::memcpy(&v, p, 8);
        return v;
      }
    case 'U': {
      uint64_t v = 0;
      std::memcpy(&v, p, field.size);  // little-endian hosts
      return static_cast<double>(v);
    }
    default: {
      uint64_t v = 0;
      std::memcpy(&v, p, field.size);
      // Sign-extend the field's top bit (shifted as unsigned: no overflow).
      const int shift = 64 - 8 * field.size;
      return static_cast<double>(static_cast<int64_t>(v << shift) >> shift);
    }
  }
}

// The packed colour (PCL: 0x00RRGGBB in a float's or an int's bytes).
uint32_t ReadPackedColour(const unsigned char *p, const PcdField &field) {
  uint32_t v = 0;
  std::memcpy(&v, p, std::min(field.size, 4));
  return v;
}

}  // namespace

OrganizedCloudImages ReadOrganizedPcd(const fs::path &path) {
  const std::string bytes = ReadFileToString(path);
  const PcdHeader header = ParseHeader(bytes, path);
  const PcdField *z = nullptr, *rgb = nullptr;
  for (const PcdField &field : header.fields) {
    if (field.name == "z") z = &field;
    if (field.name == "rgb" || field.name == "rgba") rgb = &field;
  }
  if (!z) throw Error("the cloud has no z field", path, "FIELDS");
  const size_t n = static_cast<size_t>(header.width) * header.height;
  // Sizes are checked before the images are made, so that a header that
  // promises millions of points allocates nothing without the data.
  const size_t available = bytes.size() - header.data_start;
  size_t values_per_point = 0;
  for (const PcdField &field : header.fields) values_per_point += field.count;
  if (header.data == "ascii" && available < n * values_per_point * 2)
    throw Error("the ascii data holds " + std::to_string(available) +
                    " bytes, too few for " + std::to_string(n) + " points",
                path, "DATA");
  if (header.data == "binary" && available < n * header.point_size)
    throw Error("the binary data holds " + std::to_string(available) +
                    " bytes, fewer than the " +
                    std::to_string(n * header.point_size) +
                    " of WIDTH x HEIGHT points",
                path, "DATA");
  if (header.data == "binary_compressed") {
    uint32_t compressed = 0;
    if (available >= 4)
      std::memcpy(&compressed, bytes.data() + header.data_start, 4);
    // LZF packs at most 264 bytes into 3 (a longest back reference).
    if (n * header.point_size > 100 * static_cast<size_t>(compressed) + 64)
      throw Error("the compressed data is too short for WIDTH x HEIGHT points",
                  path, "DATA");
  }
  OrganizedCloudImages images;
  images.color =
      cv::Mat(header.height, header.width, CV_8UC3, cv::Scalar::all(0));
  images.depth =
      cv::Mat(header.height, header.width, CV_32FC1, cv::Scalar(0.0f));
  const auto store = [&](size_t i, double depth, uint32_t colour) {
    float *d = images.depth.ptr<float>() + i;
    *d = std::isfinite(depth) && depth > 0.0 ? static_cast<float>(depth) : 0.0f;
    unsigned char *c = images.color.ptr<unsigned char>() + 3 * i;
    c[0] = colour & 0xff;          // blue
    c[1] = (colour >> 8) & 0xff;   // green
    c[2] = (colour >> 16) & 0xff;  // red
  };
  const unsigned char *data =
      reinterpret_cast<const unsigned char *>(bytes.data()) + header.data_start;
  if (header.data == "binary") {
    for (size_t i = 0; i < n; ++i) {
      const unsigned char *point = data + i * header.point_size;
      store(i, ReadNumber(point + z->offset, *z),
            rgb ? ReadPackedColour(point + rgb->offset, *rgb) : 0u);
    }
  } else if (header.data == "binary_compressed") {
    if (available < 8)
      throw Error("the compressed data has no sizes", path, "DATA");
    uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, data, 4);
    std::memcpy(&uncompressed, data + 4, 4);
    if (uncompressed != n * header.point_size)
      throw Error("the compressed data unpacks to " +
                      std::to_string(uncompressed) + " bytes, not the " +
                      std::to_string(n * header.point_size) +
                      " of WIDTH x HEIGHT points",
                  path, "DATA");
    if (compressed > available - 8)
      throw Error("the compressed data is cut short", path, "DATA");
    std::vector<unsigned char> unpacked(uncompressed);
    if (!DecompressLzf(data + 8, compressed, unpacked.data(), unpacked.size()))
      throw Error("the compressed data is corrupt", path, "DATA");
    // Field by field: all points' x, then all y, ...
    size_t z_start = 0, rgb_start = 0, start = 0;
    for (const PcdField &field : header.fields) {
      if (&field == z) z_start = start;
      if (&field == rgb) rgb_start = start;
      start += n * field.size * field.count;
    }
    for (size_t i = 0; i < n; ++i)
      store(i,
            ReadNumber(unpacked.data() + z_start + i * z->size * z->count, *z),
            rgb ? ReadPackedColour(
                      unpacked.data() + rgb_start + i * rgb->size * rgb->count,
                      *rgb)
                : 0u);
  } else {
    std::istringstream in(bytes.substr(header.data_start));
    std::string token;
    for (size_t i = 0; i < n; ++i) {
      double depth = 0.0;
      uint32_t colour = 0;
      for (const PcdField &field : header.fields)
        for (int k = 0; k < field.count; ++k) {
          if (!(in >> token))
            throw Error("the ascii data ends at point " + std::to_string(i) +
                            " of " + std::to_string(n),
                        path, "DATA");
          if (&field == z && k == 0) {
            depth = token == "nan" || token == "NaN" ? NAN
                                                     : std::atof(token.c_str());
          } else if (&field == rgb && k == 0) {
            if (field.type == 'F') {
              const float f = static_cast<float>(std::atof(token.c_str()));
              std::memcpy(&colour, &f, 4);
            } else {
              colour = static_cast<uint32_t>(
                  std::strtoul(token.c_str(), nullptr, 10));
            }
          }
        }
      store(i, depth, colour);
    }
  }
  return images;
}

void WriteOrganizedPcd(const fs::path &path, const OrganizedCloudImages &images,
                       float f_u, float f_v, float pp_x, float pp_y,
                       const std::string &data) {
  if (images.color.type() != CV_8UC3 || images.depth.type() != CV_32FC1 ||
      images.color.size() != images.depth.size() || images.color.empty())
    throw Error(
        "expected an 8-bit BGR colour image and a float depth image of one "
        "size",
        path);
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    throw Error("unknown DATA '" + data + "'", path, "DATA");
  const int width = images.color.cols, height = images.color.rows;
  const size_t n = static_cast<size_t>(width) * height;
  std::ostringstream out;
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
      << "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
      << "WIDTH " << width << "\nHEIGHT " << height
      << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA " << data << "\n";
  std::vector<std::array<float, 4>> points(n);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      const float z = images.depth.at<float>(v, u);
      const cv::Vec3b c = images.color.at<cv::Vec3b>(v, u);
      const uint32_t packed =
          (uint32_t{c[2]} << 16) | (uint32_t{c[1]} << 8) | c[0];
      float rgb;
      std::memcpy(&rgb, &packed, 4);
      const float nan = std::numeric_limits<float>::quiet_NaN();
      points[i] = z > 0.0f ? std::array<float, 4>{(u - pp_x) * z / f_u,
                                                  (v - pp_y) * z / f_v, z, rgb}
                           : std::array<float, 4>{nan, nan, nan, rgb};
    }
  std::string body;
  if (data == "ascii") {
    std::ostringstream text;
    text.precision(9);  // a float's digits: x, y, z read back exactly
    for (const auto &p : points)
      // The packed colour as a float in hexadecimal: its bits exactly.
      text << p[0] << " " << p[1] << " " << p[2] << " " << std::hexfloat << p[3]
           << std::defaultfloat << "\n";
    body = text.str();
  } else if (data == "binary") {
    body.resize(n * 16);
    std::memcpy(&body[0], points.data(), n * 16);
  } else {
    // Field by field, then LZF literal runs of at most 32 bytes.
    std::string soa(n * 16, '\0');
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 4; ++k)
        std::memcpy(&soa[k * n * 4 + i * 4], &points[i][k], 4);
    std::string packed;
    for (size_t i = 0; i < soa.size(); i += 32) {
      const size_t length = std::min<size_t>(32, soa.size() - i);
      packed += static_cast<char>(length - 1);
      packed.append(soa, i, length);
    }
    const uint32_t sizes[2] = {static_cast<uint32_t>(packed.size()),
                               static_cast<uint32_t>(soa.size())};
    body.assign(reinterpret_cast<const char *>(sizes), 8);
    body += packed;
  }
  WriteFileAtomically(path, out.str() + body);
}

}  // namespace kinetrack
