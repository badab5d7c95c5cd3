// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/obj_mesh.h>
#include <tiny_obj_loader.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "mesh_internal.h"

namespace kinetrack {
namespace fs = std::filesystem;

namespace {
// MTL texture names may carry options ("-bm 1 file.png") or backslashes.
fs::path CleanTextureName(const std::string &name) {
  std::string cleaned = name;
  for (char &c : cleaned)
    if (c == '\\') c = '/';
  return fs::path(cleaned);
}
// tinyobjloader silently reads malformed numbers ("nan", "inf", "1.2.3") as 0
// and wraps face indices beyond 2^31 around (2^32 + 5 reads as vertex 5);
// check every vertex and face line ourselves so that such files are rejected.
// Returns whether any vertex line carries a colour ("v x y z r g b").
bool CheckVertexAndFaceLines(const fs::path &path) {
  const std::string text = ReadFileToString(path);
  const char *cursor = text.c_str();
  const char *end = cursor + text.size();
  int line_number = 0, vertex_number = 0;
  bool has_colors = false;
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (cursor < end) {
    const char *line_end =
        static_cast<const char *>(std::memchr(cursor, '\n', end - cursor));
    if (!line_end) line_end = end;
    ++line_number;
    const char *p = cursor;
    while (p < line_end && blank(*p)) ++p;
    auto line_text = [&] {
      std::string line(cursor, line_end);
      while (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    };
    if (line_end - p > 2 && p[0] == 'v' && blank(p[1])) {
      ++vertex_number;
      p += 2;
      for (int k = 0; k < 3; ++k) {
        while (p < line_end && blank(*p)) ++p;
        char *number_end = nullptr;
        const double value = std::strtod(p, &number_end);
        const bool parsed =
            number_end != p && number_end <= line_end &&
            (number_end == line_end ||
             std::isspace(static_cast<unsigned char>(*number_end)));
        if (!parsed || !std::isfinite(value)) {
          throw Error("vertex " + std::to_string(vertex_number) + " (line " +
                          std::to_string(line_number) +
                          ") has a malformed or non-finite coordinate (NaN or "
                          "infinity): '" +
                          line_text() + "'",
                      path);
        }
        p = number_end;
      }
      while (p < line_end && blank(*p)) ++p;
      if (p < line_end && *p != '#') has_colors = true;
    } else if (line_end - p > 2 && p[0] == 'f' && blank(p[1])) {
      // Every index of "f a/b/c ...": an integer of at most 2^31 - 1 in
      // magnitude (negative ones count back from the last vertex).
      for (p += 2; p < line_end;) {
        if (blank(*p) || *p == '/') {
          ++p;
          continue;
        }
        if (*p == '#') break;
        char *number_end = nullptr;
        errno = 0;
        const long long value = std::strtoll(p, &number_end, 10);
        if (number_end == p) break;  // tinyobjloader reports the rest
        if (errno == ERANGE || value > 2147483647LL || value < -2147483647LL)
          throw Error("face index " +
                          std::string(p, static_cast<const char *>(number_end)) +
                          " (line " +
                          std::to_string(line_number) +
                          ") is beyond 2^31 - 1, more vertices than an OBJ "
                          "file can hold: '" +
                          line_text() + "'",
                      path);
        p = number_end;
      }
    }
    cursor = line_end + 1;
  }
  return has_colors;
}

// OBJ names end at white space and must be unique; other formats' are not.
std::string WrittenMaterialName(const Mesh &mesh, size_t index) {
  const std::string &name = mesh.materials[index].name;
  bool usable = !name.empty();
  for (char c : name)
    if (std::isspace(static_cast<unsigned char>(c))) usable = false;
  for (size_t other = 0; usable && other < index; ++other)
    if (mesh.materials[other].name == name) usable = false;
  return usable ? name : "material" + std::to_string(index);
}

}  // namespace

Mesh ReadObjMesh(const fs::path &path, const ObjReadOptions &options) {
  std::error_code error_code;
  if (!fs::exists(path, error_code))
    throw Error("mesh file does not exist", path);
  if (fs::is_directory(path, error_code))
    throw Error("expected an OBJ file, found a directory", path);
  if (path.extension() != ".obj" && path.extension() != ".OBJ")
    KINETRACK_LOG(kWarning)
        << path.string() << ": file does not end in .obj; reading it as OBJ";

  const bool has_vertex_colors = CheckVertexAndFaceLines(path);
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = has_vertex_colors;
  config.mtl_search_path = path.parent_path().string();
  tinyobj::ObjReader reader;
  const bool parsed = reader.ParseFromFile(path.string(), config);
  if (!parsed) {
    std::string reason = reader.Error();
    while (!reason.empty() && (reason.back() == '\n' || reason.back() == '\r'))
      reason.pop_back();
    throw Error(
        "could not parse OBJ file" + (reason.empty() ? "" : ": " + reason),
        path);
  }
  if (!reader.Warning().empty()) {
    std::istringstream lines(reader.Warning());
    std::string line;
    int n_warnings = 0;
    while (std::getline(lines, line))
      if (!line.empty() && n_warnings++ < 3)
        KINETRACK_LOG(kDebug) << path.string() << ": " << line;
  }

  const tinyobj::attrib_t &attributes = reader.GetAttrib();
  Mesh mesh;
  const size_t n_vertices = attributes.vertices.size() / 3;
  mesh.vertices.resize(n_vertices);
  for (size_t i = 0; i < n_vertices; ++i) {
    Eigen::Vector3f vertex(attributes.vertices[3 * i],
                           attributes.vertices[3 * i + 1],
                           attributes.vertices[3 * i + 2]);
    if (!vertex.allFinite())
      throw Error("vertex " + std::to_string(i + 1) +
                      " has a non-finite coordinate (NaN or infinity)",
                  path);
    mesh.vertices[i] = vertex;
  }
  if (has_vertex_colors && attributes.colors.size() == 3 * n_vertices) {
    mesh.vertex_colors.resize(n_vertices);
    for (size_t i = 0; i < n_vertices; ++i) {
      const Eigen::Vector3f color(attributes.colors[3 * i],
                                  attributes.colors[3 * i + 1],
                                  attributes.colors[3 * i + 2]);
      if (!color.allFinite())
        throw Error("vertex " + std::to_string(i + 1) +
                        " has a non-finite colour",
                    path);
      mesh.vertex_colors[i] = color.cwiseMax(0.0f).cwiseMin(1.0f);
    }
  }
  const size_t n_texcoords = attributes.texcoords.size() / 2;
  mesh.texcoords.resize(n_texcoords);
  for (size_t i = 0; i < n_texcoords; ++i)
    mesh.texcoords[i] = {attributes.texcoords[2 * i],
                         attributes.texcoords[2 * i + 1]};

  for (const tinyobj::material_t &source : reader.GetMaterials()) {
    Material material;
    material.name = source.name;
    material.diffuse_color = {source.diffuse[0], source.diffuse[1],
                              source.diffuse[2]};
    if (!source.diffuse_texname.empty()) {
      material.diffuse_texture_path =
          (path.parent_path() / CleanTextureName(source.diffuse_texname))
              .lexically_normal();
      if (options.load_textures) internal::LoadDiffuseTexture(path, &material);
    }
    mesh.materials.push_back(std::move(material));
  }

  const bool has_texcoords = n_texcoords > 0;
  for (const tinyobj::shape_t &shape : reader.GetShapes()) {
    size_t offset = 0;
    for (size_t face = 0; face < shape.mesh.num_face_vertices.size(); ++face) {
      const int n_face_vertices = shape.mesh.num_face_vertices[face];
      if (n_face_vertices != 3) {  // lines or points left after triangulation
        offset += n_face_vertices;
        continue;
      }
      std::array<int, 3> triangle{}, texcoord{-1, -1, -1};
      for (int k = 0; k < 3; ++k) {
        const tinyobj::index_t &index = shape.mesh.indices[offset + k];
        if (index.vertex_index < 0 ||
            static_cast<size_t>(index.vertex_index) >= n_vertices)
          throw Error("face in shape '" + shape.name + "' references vertex " +
                          std::to_string(index.vertex_index + 1) +
                          " but the file has " + std::to_string(n_vertices) +
                          " vertices",
                      path);
        triangle[k] = index.vertex_index;
        if (index.texcoord_index >= 0 &&
            static_cast<size_t>(index.texcoord_index) < n_texcoords)
          texcoord[k] = index.texcoord_index;
      }
      offset += 3;
      mesh.triangles.push_back(triangle);
      if (has_texcoords) mesh.triangle_texcoords.push_back(texcoord);
      const int material = face < shape.mesh.material_ids.size()
                               ? shape.mesh.material_ids[face]
                               : -1;
      mesh.triangle_materials.push_back(
          material >= 0 && static_cast<size_t>(material) < mesh.materials.size()
              ? material
              : -1);
    }
  }
  if (mesh.triangles.empty())
    throw Error("OBJ file has no faces (a mesh needs at least one triangle)",
                path);
  mesh.ComputeNormals();
  return mesh;
}

void WriteObjMesh(const Mesh &mesh, const fs::path &path) {
  std::ostringstream out;
  out.precision(9);
  out << "# written by kinetrack\n";
  const bool with_materials =
      !mesh.materials.empty() &&
      mesh.triangle_materials.size() == mesh.triangles.size();
  if (with_materials) {
    // Materials go to <stem>.mtl; textures are copied next to the file.
    const fs::path mtl_path = fs::path(path).replace_extension(".mtl");
    std::ostringstream mtl;
    mtl << "# written by kinetrack\n";
    for (size_t m = 0; m < mesh.materials.size(); ++m) {
      const Material &material = mesh.materials[m];
      mtl << "newmtl " << WrittenMaterialName(mesh, m) << "\n";
      mtl << "Kd " << material.diffuse_color.x() << " "
          << material.diffuse_color.y() << " " << material.diffuse_color.z()
          << "\n";
      if (!material.diffuse_texture_path.empty() &&
          fs::exists(material.diffuse_texture_path)) {
        const fs::path texture =
            path.parent_path() / material.diffuse_texture_path.filename();
        std::error_code error;
        if (!fs::exists(texture) ||
            !fs::equivalent(texture, material.diffuse_texture_path, error))
          fs::copy_file(material.diffuse_texture_path, texture,
                        fs::copy_options::overwrite_existing);
        mtl << "map_Kd " << texture.filename().string() << "\n";
      } else if (!material.diffuse_texture.empty()) {
        // A texture without a file of its own (embedded in a GLB, say).
        const fs::path texture =
            path.parent_path() / (path.stem().string() + "_texture" +
                                  std::to_string(m) + ".png");
        if (!cv::imwrite(texture.string(), material.diffuse_texture))
          throw Error("could not write the texture of material '" +
                          material.name + "'",
                      texture);
        mtl << "map_Kd " << texture.filename().string() << "\n";
      }
    }
    WriteFileAtomically(mtl_path, mtl.str());
    out << "mtllib " << mtl_path.filename().string() << "\n";
  }
  const bool with_colors = mesh.vertex_colors.size() == mesh.vertices.size();
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f &v = mesh.vertices[i];
    out << "v " << v.x() << " " << v.y() << " " << v.z();
    if (with_colors)
      out << " " << mesh.vertex_colors[i].x() << " "
          << mesh.vertex_colors[i].y() << " " << mesh.vertex_colors[i].z();
    out << "\n";
  }
  for (const auto &t : mesh.texcoords)
    out << "vt " << t.x() << " " << t.y() << "\n";
  const bool with_texcoords =
      mesh.triangle_texcoords.size() == mesh.triangles.size();
  int current_material = -1;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (with_materials && mesh.triangle_materials[i] != current_material &&
        mesh.triangle_materials[i] >= 0 &&
        mesh.triangle_materials[i] < static_cast<int>(mesh.materials.size())) {
      current_material = mesh.triangle_materials[i];
      out << "usemtl " << WrittenMaterialName(mesh, current_material) << "\n";
    }
    out << "f";
    for (int k = 0; k < 3; ++k) {
      out << " " << mesh.triangles[i][k] + 1;
      if (with_texcoords && mesh.triangle_texcoords[i][k] >= 0)
        out << "/" << mesh.triangle_texcoords[i][k] + 1;
    }
    out << "\n";
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace kinetrack
