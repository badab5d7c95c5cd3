// SPDX-License-Identifier: MIT
// kinetrack's own PLY reader. It replaced Assimp's for PLY after fuzzing
// kept finding inputs on which Assimp's reader hung, asked for gigabytes or
// crashed (docs/reliability.md); every count here is checked against what
// the file can hold before anything is reserved.
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/ply_mesh.h>

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string_view>

#include "mesh_internal.h"

namespace kinetrack {
namespace fs = std::filesystem;

namespace {

enum class PlyType {
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kFloat32,
  kFloat64
};

bool ParsePlyType(std::string_view word, PlyType *type) {
  struct Name {
    const char *name;
    PlyType type;
  };
  static const Name kNames[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},
      {"uchar", PlyType::kUint8},    {"uint8", PlyType::kUint8},
      {"short", PlyType::kInt16},    {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},
      {"int", PlyType::kInt32},      {"int32", PlyType::kInt32},
      {"uint", PlyType::kUint32},    {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32},
      {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64}};
  for (const Name &name : kNames)
    if (word == name.name) {
      *type = name.type;
      return true;
    }
  return false;
}

int TypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kFloat64:
      return 8;
    default:
      return 4;
  }
}

bool IsFloatType(PlyType type) {
  return type == PlyType::kFloat32 || type == PlyType::kFloat64;
}

// What an integer colour channel's largest value is (float ones are [0, 1]).
double ColorScale(PlyType type) {
  switch (type) {
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 65535.0;
    case PlyType::kFloat32:
    case PlyType::kFloat64:
      return 1.0;
    default:
      return 255.0;
  }
}

std::string FormatNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType count_type = PlyType::kUint8;  ///< a list's count
  PlyType type = PlyType::kFloat32;      ///< the value, or each list entry
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  int header_line = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyEncoding { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  std::string texture_file;  ///< from "comment TextureFile <name>"
  size_t body_start = 0;     ///< byte offset of the first element
};

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
    const size_t start = k;
    while (k < line.size() && line[k] != ' ' && line[k] != '\t') ++k;
    if (k > start) words.push_back(line.substr(start, k - start));
  }
  return words;
}

PlyHeader ReadHeader(const std::string &bytes, const fs::path &path) {
  PlyHeader header;
  auto refuse_line = [&](int number, std::string_view line,
                         const std::string &why) {
    std::string shown(line.substr(0, 80));
    for (char &c : shown)
      if (static_cast<unsigned char>(c) < 32) c = '?';
    return Error("PLY header line " + std::to_string(number) + " ('" + shown +
                     "') " + why,
                 path);
  };
  // Said first where it is the reason the lines after the header fail.
  if (bytes.compare(0, 3, "ply") == 0 &&
      bytes.find("end_header") == std::string::npos)
    throw Error(
        "PLY header has no end_header line (truncated or not a PLY "
        "file)",
        path);
  size_t at = 0;
  int number = 0;
  bool format = false, ended = false;
  while (at < bytes.size()) {
    size_t end = bytes.find('\n', at);
    if (end == std::string::npos) end = bytes.size();
    std::string_view line(bytes.data() + at, end - at);
    at = end + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find('\0') != std::string_view::npos)
      throw refuse_line(number, line, "holds a NUL byte (not a PLY header)");
    const std::vector<std::string_view> w = SplitWords(line);
    if (number == 1) {
      if (w.size() != 1 || w[0] != "ply")
        throw Error("not a PLY file (it does not start with a 'ply' line)",
                    path);
      continue;
    }
    if (w.empty()) continue;
    const std::string_view keyword = w[0];
    if (keyword == "end_header") {
      if (w.size() != 1)
        throw refuse_line(number, line, "is not end_header alone");
      ended = true;
      break;
    }
    if (keyword == "comment") {
      if (w.size() >= 3 && (w[1] == "TextureFile" || w[1] == "texturefile")) {
        // The name is the rest of the line (it may hold spaces).
        const size_t name_start = w[2].data() - line.data();
        std::string name(line.substr(name_start));
        while (!name.empty() && (name.back() == ' ' || name.back() == '\t'))
          name.pop_back();
        header.texture_file = name;
      }
      continue;
    }
    if (keyword == "obj_info") continue;
    if (keyword == "format") {
      if (format) throw refuse_line(number, line, "is a second format line");
      if (w.size() != 3 || w[2] != "1.0")
        throw refuse_line(number, line,
                          "is not 'format <encoding> 1.0' (encoding ascii, "
                          "binary_little_endian or binary_big_endian)");
      if (w[1] == "ascii")
        header.encoding = PlyEncoding::kAscii;
      else if (w[1] == "binary_little_endian")
        header.encoding = PlyEncoding::kBinaryLittleEndian;
      else if (w[1] == "binary_big_endian")
        header.encoding = PlyEncoding::kBinaryBigEndian;
      else
        throw refuse_line(number, line,
                          "names an unknown encoding (expected ascii, "
                          "binary_little_endian or binary_big_endian)");
      format = true;
      continue;
    }
    if (keyword == "element") {
      if (w.size() != 3 ||
          w[2].find_first_not_of("0123456789") != std::string_view::npos ||
          w[2].size() > 12)
        throw refuse_line(number, line,
                          "is not 'element <name> <count>' with a count of "
                          "at most 12 digits");
      for (const PlyElement &previous : header.elements)
        if (previous.name == w[1])
          throw refuse_line(
              number, line,
              "declares a second element '" + std::string(w[1]) + "'");
      PlyElement element;
      element.name = std::string(w[1]);
      element.count = static_cast<size_t>(std::stoull(std::string(w[2])));
      element.header_line = number;
      header.elements.push_back(std::move(element));
      continue;
    }
    if (keyword == "property") {
      if (header.elements.empty())
        throw refuse_line(number, line, "comes before any element");
      PlyProperty property;
      bool valid = false;
      if (w.size() == 3) {
        valid = ParsePlyType(w[1], &property.type);
        property.name = std::string(w[2]);
      } else if (w.size() == 5 && w[1] == "list") {
        valid = ParsePlyType(w[2], &property.count_type) &&
                !IsFloatType(property.count_type) &&
                ParsePlyType(w[3], &property.type);
        property.list = true;
        property.name = std::string(w[4]);
      }
      if (!valid)
        throw refuse_line(number, line,
                          "is not 'property <type> <name>' or 'property list "
                          "<integer type> <type> <name>' (types char, uchar, "
                          "short, ushort, int, uint, float, double)");
      PlyElement &element = header.elements.back();
      for (const PlyProperty &previous : element.properties)
        if (previous.name == property.name)
          throw refuse_line(number, line,
                            "declares a second property '" + property.name +
                                "' of element '" + element.name + "'");
      element.properties.push_back(std::move(property));
      continue;
    }
    throw refuse_line(number, line,
                      "is not a PLY header line (expected format, element, "
                      "property, comment, obj_info or end_header)");
  }
  if (!ended)
    throw Error(
        "PLY header has no end_header line (truncated or not a PLY "
        "file)",
        path);
  if (!format)
    throw Error(
        "PLY header names no format (ascii, binary_little_endian or "
        "binary_big_endian)",
        path);
  header.body_start = std::min(at, bytes.size());
  // Counts the file cannot hold are refused before anything is reserved:
  // every value takes at least one byte in binary, and a character and a
  // separator in ASCII.
  const size_t body = bytes.size() - header.body_start;
  for (const PlyElement &element : header.elements) {
    if (element.count > 0 && element.properties.empty())
      throw Error("PLY element '" + element.name + "' (header line " +
                      std::to_string(element.header_line) + ") has " +
                      std::to_string(element.count) +
                      " entries but no properties",
                  path);
    size_t least = 0;  // bytes per entry, at least
    for (const PlyProperty &property : element.properties)
      least +=
          header.encoding == PlyEncoding::kAscii
              ? 2
              : TypeSize(property.list ? property.count_type : property.type);
    if (element.count > 0 && element.count > (body + 1) / least)
      throw Error("PLY header declares " + std::to_string(element.count) + " " +
                      element.name + " elements, more than the " +
                      std::to_string(body) +
                      " bytes after the header hold (truncated or not a PLY "
                      "file)",
                  path);
  }
  return header;
}

template <typename T>
double FromBytes(const unsigned char *raw) {
  T value;
  std::memcpy(&value, raw, sizeof(T));
  return static_cast<double>(value);
}

// Reads the body's values in order, ASCII or binary.
class PlyBodyReader {
 public:
  PlyBodyReader(const std::string &bytes, const PlyHeader &header,
                const fs::path &path)
      : bytes_(bytes),
        at_(header.body_start),
        encoding_(header.encoding),
        path_(path) {
    const uint16_t probe = 1;
    uint8_t first;
    std::memcpy(&first, &probe, 1);
    const bool host_little = first == 1;
    swap_ = (encoding_ == PlyEncoding::kBinaryLittleEndian && !host_little) ||
            (encoding_ == PlyEncoding::kBinaryBigEndian && host_little);
    if (encoding_ == PlyEncoding::kAscii) {
      const size_t nul = bytes_.find('\0', at_);
      if (nul != std::string::npos)
        throw Error("ASCII PLY body holds a NUL byte at byte " +
                        std::to_string(nul) + " (not a text file)",
                    path_);
    }
  }

  /// Where the reader is, for messages ("vertex 7, property 'x'").
  void SetPlace(const PlyElement *element, size_t index,
                const PlyProperty *property) {
    element_ = element;
    index_ = index;
    property_ = property;
  }

  double Read(PlyType type) {
    return encoding_ == PlyEncoding::kAscii ? ReadAscii(type)
                                            : ReadBinary(type);
  }

  /// A list's count, checked against what the rest of the file holds.
  size_t ReadCount(const PlyProperty &property) {
    const double value = Read(property.count_type);
    if (!(value >= 0.0) || value != std::floor(value))
      throw Failure("a list count must be a whole number not below 0, got " +
                    FormatNumber(value));
    const size_t left = bytes_.size() - std::min(at_, bytes_.size());
    const size_t room = encoding_ == PlyEncoding::kAscii
                            ? (left + 1) / 2
                            : left / TypeSize(property.type);
    if (value > static_cast<double>(room))
      throw Failure("the list declares " + FormatNumber(value) +
                    " entries, more than the rest of the file holds (" +
                    std::to_string(room) + "; truncated or not a PLY file)");
    return static_cast<size_t>(value);
  }

  Error Failure(const std::string &why) const {
    std::string place = "PLY";
    if (element_)
      place += " " + element_->name + " " + std::to_string(index_ + 1) +
               " of " + std::to_string(element_->count);
    if (property_) place += ", property '" + property_->name + "'";
    return Error(place + ": " + why, path_);
  }

 private:
  double ReadAscii(PlyType type) {
    const size_t n = bytes_.size();
    auto blank = [](char c) {
      return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' ||
             c == '\f';
    };
    while (at_ < n && blank(bytes_[at_])) ++at_;
    if (at_ >= n) throw Failure("the file ends here (truncated)");
    const size_t start = at_;
    while (at_ < n && !blank(bytes_[at_])) ++at_;
    const char *first = bytes_.data() + start, *last = bytes_.data() + at_;
    if (first < last && *first == '+') ++first;
    double value = 0.0;
    const std::from_chars_result result = std::from_chars(first, last, value);
    if (result.ec != std::errc() || result.ptr != last) {
      std::string shown(bytes_.data() + start,
                        std::min<size_t>(at_ - start, 40));
      for (char &c : shown)
        if (static_cast<unsigned char>(c) < 32) c = '?';
      throw Failure("'" + shown + "' is not a number");
    }
    if (!IsFloatType(type) && std::isfinite(value) &&
        value != std::floor(value))
      throw Failure("'" + std::string(first, last) +
                    "' is not a whole number, as its integer type needs");
    return value;
  }

  double ReadBinary(PlyType type) {
    const int size = TypeSize(type);
    if (at_ + size > bytes_.size())
      throw Failure("the file ends here (truncated)");
    unsigned char raw[8];
    std::memcpy(raw, bytes_.data() + at_, size);
    at_ += size;
    if (swap_) std::reverse(raw, raw + size);
    switch (type) {
      case PlyType::kInt8:
        return FromBytes<int8_t>(raw);
      case PlyType::kUint8:
        return FromBytes<uint8_t>(raw);
      case PlyType::kInt16:
        return FromBytes<int16_t>(raw);
      case PlyType::kUint16:
        return FromBytes<uint16_t>(raw);
      case PlyType::kInt32:
        return FromBytes<int32_t>(raw);
      case PlyType::kUint32:
        return FromBytes<uint32_t>(raw);
      case PlyType::kFloat32:
        return FromBytes<float>(raw);
      case PlyType::kFloat64:
        return FromBytes<double>(raw);
    }
    return 0.0;
  }

  const std::string &bytes_;
  size_t at_;
  PlyEncoding encoding_;
  bool swap_ = false;
  const fs::path &path_;
  const PlyElement *element_ = nullptr;
  size_t index_ = 0;
  const PlyProperty *property_ = nullptr;
};

// A value as a float; out of float's range (or NaN) is not finite, without
// the undefined conversion of an out-of-range double.
float ToFloat(double value) {
  if (!(std::abs(value) <= static_cast<double>(FLT_MAX)))
    return std::numeric_limits<float>::infinity();
  return static_cast<float>(value);
}

// Which of the vertex element's properties mean what (-1: absent).
struct VertexLayout {
  int position[3] = {-1, -1, -1};
  int color[3] = {-1, -1, -1};
  int texcoord[2] = {-1, -1};
};

VertexLayout FindVertexLayout(const PlyElement &element, const fs::path &path) {
  VertexLayout layout;
  auto find = [&](std::initializer_list<const char *> names) {
    for (const char *name : names)
      for (size_t p = 0; p < element.properties.size(); ++p)
        if (element.properties[p].name == name) return static_cast<int>(p);
    return -1;
  };
  const char *const kAxes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    layout.position[k] = find({kAxes[k]});
    if (layout.position[k] < 0)
      throw Error("PLY element 'vertex' (header line " +
                      std::to_string(element.header_line) +
                      ") has no property '" + kAxes[k] + "'",
                  path);
  }
  layout.color[0] = find({"red", "diffuse_red", "r"});
  layout.color[1] = find({"green", "diffuse_green", "g"});
  layout.color[2] = find({"blue", "diffuse_blue", "b"});
  if (layout.color[0] < 0 || layout.color[1] < 0 || layout.color[2] < 0)
    layout.color[0] = layout.color[1] = layout.color[2] = -1;
  layout.texcoord[0] = find({"u", "s", "texture_u", "texture_s"});
  layout.texcoord[1] = find({"v", "t", "texture_v", "texture_t"});
  if (layout.texcoord[0] < 0 || layout.texcoord[1] < 0)
    layout.texcoord[0] = layout.texcoord[1] = -1;
  for (const int *indices : {layout.position, layout.color, layout.texcoord})
    for (int k = 0; k < (indices == layout.texcoord ? 2 : 3); ++k)
      if (indices[k] >= 0 && element.properties[indices[k]].list)
        throw Error("PLY vertex property '" +
                        element.properties[indices[k]].name +
                        "' is a list (expected a single value)",
                    path);
  return layout;
}

}  // namespace

Mesh ReadPlyMesh(const fs::path &path, const MeshReadOptions &options) {
  const std::string bytes = ReadFileToString(path);
  const PlyHeader header = ReadHeader(bytes, path);
  PlyBodyReader reader(bytes, header, path);
  const PlyElement *vertex_element = nullptr, *face_element = nullptr;
  for (const PlyElement &element : header.elements) {
    if (element.name == "vertex") vertex_element = &element;
    if (element.name == "face") face_element = &element;
  }
  if (!vertex_element)
    throw Error("PLY header declares no 'vertex' element", path);
  if (!face_element)
    throw Error(
        "PLY header declares no 'face' element (a point cloud, not a "
        "mesh)",
        path);
  const VertexLayout vertex_layout = FindVertexLayout(*vertex_element, path);
  int face_indices = -1, face_texcoords = -1;
  for (size_t p = 0; p < face_element->properties.size(); ++p) {
    const PlyProperty &property = face_element->properties[p];
    if (property.name == "vertex_indices" || property.name == "vertex_index")
      face_indices = static_cast<int>(p);
    if (property.name == "texcoord") face_texcoords = static_cast<int>(p);
  }
  if (face_indices < 0 || !face_element->properties[face_indices].list ||
      IsFloatType(face_element->properties[face_indices].type))
    throw Error("PLY element 'face' (header line " +
                    std::to_string(face_element->header_line) +
                    ") has no integer list 'vertex_indices'",
                path);
  if (face_texcoords >= 0 && !face_element->properties[face_texcoords].list)
    face_texcoords = -1;

  Mesh mesh;
  const bool with_colors = vertex_layout.color[0] >= 0;
  const bool vertex_uv = vertex_layout.texcoord[0] >= 0;
  mesh.vertices.reserve(vertex_element->count);
  if (with_colors) mesh.vertex_colors.reserve(vertex_element->count);
  if (vertex_uv) mesh.texcoords.reserve(vertex_element->count);
  std::vector<double> values;
  std::vector<double> corners, corner_uv;
  for (const PlyElement &element : header.elements) {
    const bool is_vertex = &element == vertex_element;
    const bool is_face = &element == face_element;
    values.resize(element.properties.size());
    for (size_t i = 0; i < element.count; ++i) {
      for (size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty &property = element.properties[p];
        reader.SetPlace(&element, i, &property);
        if (!property.list) {
          values[p] = reader.Read(property.type);
          continue;
        }
        const size_t count = reader.ReadCount(property);
        std::vector<double> *kept =
            !is_face                                ? nullptr
            : static_cast<int>(p) == face_indices   ? &corners
            : static_cast<int>(p) == face_texcoords ? &corner_uv
                                                    : nullptr;
        if (kept) kept->resize(count);
        for (size_t k = 0; k < count; ++k) {
          const double value = reader.Read(property.type);
          if (kept) (*kept)[k] = value;
        }
      }
      reader.SetPlace(&element, i, nullptr);
      if (is_vertex) {
        const Eigen::Vector3f vertex(
            ToFloat(values[vertex_layout.position[0]]),
            ToFloat(values[vertex_layout.position[1]]),
            ToFloat(values[vertex_layout.position[2]]));
        if (!vertex.allFinite())
          throw reader.Failure(
              "a non-finite or out-of-range coordinate (NaN or infinity)");
        mesh.vertices.push_back(vertex);
        if (with_colors) {
          Eigen::Vector3f color;
          for (int k = 0; k < 3; ++k) {
            const PlyProperty &channel =
                element.properties[vertex_layout.color[k]];
            color[k] = ToFloat(values[vertex_layout.color[k]] /
                               ColorScale(channel.type));
          }
          if (!color.allFinite())
            throw reader.Failure("a non-finite colour (NaN or infinity)");
          mesh.vertex_colors.push_back(color.cwiseMax(0.0f).cwiseMin(1.0f));
        }
        if (vertex_uv) {
          const Eigen::Vector2f uv(ToFloat(values[vertex_layout.texcoord[0]]),
                                   ToFloat(values[vertex_layout.texcoord[1]]));
          if (!uv.allFinite())
            throw reader.Failure(
                "non-finite texture coordinates (NaN or infinity)");
          mesh.texcoords.push_back(uv);
        }
      }
      if (is_face) {
        // Indices are checked once every vertex is known (a file may list
        // its faces first).
        for (double index : corners)
          if (!(index >= 0.0) || index >= 2147483647.0)
            throw reader.Failure("vertex index " + FormatNumber(index) +
                                 " is negative or too large");
        const bool with_uv = face_texcoords >= 0 && !corner_uv.empty();
        if (with_uv && corner_uv.size() != 2 * corners.size())
          throw reader.Failure("its 'texcoord' list holds " +
                               std::to_string(corner_uv.size()) +
                               " values for " + std::to_string(corners.size()) +
                               " corners (expected two per corner)");
        for (double value : corner_uv)
          if (!std::isfinite(ToFloat(value)))
            throw reader.Failure(
                "non-finite texture coordinates (NaN or infinity)");
        // Points and lines are dropped; polygons are fanned.
        const int first_uv = static_cast<int>(mesh.texcoords.size());
        if (with_uv && corners.size() >= 3)
          for (size_t k = 0; k < corners.size(); ++k)
            mesh.texcoords.emplace_back(
                static_cast<float>(corner_uv[2 * k]),
                static_cast<float>(corner_uv[2 * k + 1]));
        for (size_t k = 1; k + 1 < corners.size(); ++k) {
          mesh.triangles.push_back({static_cast<int>(corners[0]),
                                    static_cast<int>(corners[k]),
                                    static_cast<int>(corners[k + 1])});
          if (with_uv)
            mesh.triangle_texcoords.push_back(
                {first_uv, first_uv + static_cast<int>(k),
                 first_uv + static_cast<int>(k) + 1});
          else if (vertex_uv)
            mesh.triangle_texcoords.push_back(mesh.triangles.back());
          else if (face_texcoords >= 0)
            mesh.triangle_texcoords.push_back({-1, -1, -1});
        }
        corners.clear();
        corner_uv.clear();
      }
    }
  }
  const int n_vertices = static_cast<int>(mesh.vertices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int index : mesh.triangles[t])
      if (index >= n_vertices)
        throw Error("PLY face " + std::to_string(t + 1) +
                        " (as triangles) references vertex " +
                        std::to_string(index) + " of " +
                        std::to_string(n_vertices) + " (indices start at 0)",
                    path);
  if (mesh.triangles.empty())
    throw Error("mesh file has no triangles (a mesh needs at least one)", path);
  int material = -1;
  if (!header.texture_file.empty() && !mesh.triangle_texcoords.empty()) {
    Material textured;
    textured.name = fs::path(header.texture_file).stem().string();
    std::string name = header.texture_file;
    std::replace(name.begin(), name.end(), '\\', '/');
    textured.diffuse_texture_path =
        (path.parent_path() / fs::path(name)).lexically_normal();
    if (options.load_textures) internal::LoadDiffuseTexture(path, &textured);
    mesh.materials.push_back(std::move(textured));
    material = 0;
  }
  mesh.triangle_materials.assign(mesh.triangles.size(), material);
  internal::MergeVerticesByPosition(&mesh);
  mesh.ComputeNormals();
  return mesh;
}

}  // namespace kinetrack
