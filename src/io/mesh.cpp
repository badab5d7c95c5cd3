// SPDX-License-Identifier: MIT
#include <kinetrack/build_config.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/mesh.h>
#include <kinetrack/io/obj_mesh.h>
#include <kinetrack/io/ply_mesh.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <string_view>
#include <unordered_map>

#if KINETRACK_HAVE_ASSIMP
#include <assimp/BaseImporter.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#endif

#include "mesh_internal.h"

namespace kinetrack {
namespace fs = std::filesystem;

void Mesh::ComputeNormals() {
  vertex_normals.assign(vertices.size(), Eigen::Vector3f::Zero());
  face_normals.resize(triangles.size());
  face_offsets.resize(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    const auto &triangle = triangles[i];
    const Eigen::Vector3f &a = vertices[triangle[0]];
    const Eigen::Vector3f &b = vertices[triangle[1]];
    const Eigen::Vector3f &c = vertices[triangle[2]];
    const Eigen::Vector3f area_normal = (b - a).cross(c - a);  // |n| = 2 area
    for (int index : triangle) vertex_normals[index] += area_normal;
    const float norm = area_normal.norm();
    face_normals[i] = norm > 0.0f ? Eigen::Vector3f(area_normal / norm)
                                  : Eigen::Vector3f::Zero();
    face_offsets[i] = face_normals[i].dot(a);
  }
  for (auto &normal : vertex_normals) {
    const float norm = normal.norm();
    normal =
        norm > 0.0f ? Eigen::Vector3f(normal / norm) : Eigen::Vector3f::UnitZ();
  }
}

void Mesh::FlipWinding() {
  for (auto &triangle : triangles) std::swap(triangle[0], triangle[2]);
  for (auto &triangle : triangle_texcoords) std::swap(triangle[0], triangle[2]);
  ComputeNormals();
}

void Mesh::Scale(float factor) {
  for (auto &vertex : vertices) vertex *= factor;
  ComputeNormals();
}

Eigen::AlignedBox3f Mesh::Bounds() const {
  Eigen::AlignedBox3f box;
  for (const auto &vertex : vertices) box.extend(vertex);
  return box;
}

namespace {

std::string LowerExtension(const fs::path &path) {
  std::string extension = path.extension().string();
  for (char &c : extension)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension;
}

std::string JoinedExtensions() {
  std::string joined;
  for (const std::string &extension : ReadableMeshExtensions())
    joined += (joined.empty() ? "" : " ") + extension;
  return joined;
}

void CheckReadableFile(const fs::path &path) {
  std::error_code error_code;
  if (!fs::exists(path, error_code))
    throw Error("mesh file does not exist", path);
  if (fs::is_directory(path, error_code))
    throw Error("expected a mesh file, found a directory", path);
  if (!fs::is_regular_file(path, error_code))
    throw Error("expected a regular mesh file (not a pipe or device)", path);
}

#if KINETRACK_HAVE_ASSIMP

// Whether the file starts with PLY's magic line ("ply" and a line break),
// which Assimp's signature check accepts.
bool StartsLikePly(const fs::path &path) {
  std::ifstream in(path, std::ios::binary);
  char head[5] = {};
  in.read(head, 4);
  if (in.gcount() < 4) return false;
  const std::string start(head, 4);
  return (start.compare(0, 3, "ply") == 0 || start.compare(0, 3, "PLY") == 0) &&
         (start[3] == '\n' || start[3] == '\r' || start[3] == ' ');
}

// Assimp's OFF reader allocates the vertex and face counts of the header
// before reading any (found by fuzz/mesh_fuzzer: a 100-byte file asked for
// 53 GB): counts larger than the file could hold are an error here.
void CheckOffHeader(const fs::path &path) {
  std::error_code error;
  const uintmax_t file_size = fs::file_size(path, error);
  if (error) return;  // CheckReadableFile has said what it could
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(&head[0], static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  std::istringstream lines(head);
  std::vector<std::string> tokens;
  for (std::string line; tokens.size() < 4 && std::getline(lines, line);) {
    const size_t comment = line.find('#');
    if (comment != std::string::npos) line.erase(comment);
    std::istringstream words(line);
    for (std::string word; tokens.size() < 4 && words >> word;)
      tokens.push_back(word);
  }
  size_t first = 0;
  // [ST][C][N][4][n]OFF, optionally BINARY (whose counts are binary too).
  // A count may follow the keyword without a space ("OFF777..." reads as
  // the vertex count 777...; found by fuzz/mesh_fuzzer: Assimp looped over
  // the wrapped-around count for minutes).
  const size_t keyword =
      tokens.empty() ? std::string::npos : tokens[0].find("OFF");
  if (keyword != std::string::npos && keyword <= 4) {
    const std::string rest = tokens[0].substr(keyword + 3);
    if (rest.empty()) {
      if (tokens.size() > 1 && tokens[1] == "BINARY") return;
      first = 1;
    } else {
      tokens[0] = rest;
    }
  }
  const char *const kWhat[] = {"vertices", "faces"};
  for (size_t i = 0; i < 2 && first + i < tokens.size(); ++i) {
    // The digits a number parser would take ("333\xd7..." reads as 333).
    const std::string &token = tokens[first + i];
    const std::string count =
        token.substr(0, token.find_first_not_of("0123456789"));
    if (count.empty()) return;
    // Every vertex or face takes at least two bytes of text.
    if (count.size() > 15 || std::stoull(count) > file_size / 2)
      throw Error("OFF header declares " + count + " " + kWhat[i] +
                      ", more than a file of " + std::to_string(file_size) +
                      " bytes holds (truncated or not an OFF file)",
                  path);
  }
}

// Where several of Assimp's importers claim a file's extension (.gltf and
// .glb: glTF 1 and 2), Assimp asks each whether it recognises the content,
// and where none does it tries every importer whose signature check passes
// (found by fuzz/mesh_fuzzer: a .glb holding "quick3ds..." went to the Quick3D
// reader, which asked for 900 GB). A file that is not what its extension says
// is an error here, before that fallback. The importers are chosen as Assimp
// chooses them: by the end of the file name, ignoring case.
void CheckContentMatchesExtension(const Assimp::Importer &importer,
                                  const fs::path &path) {
  const std::string name = path.filename().string();
  std::vector<Assimp::BaseImporter *> claiming;
  std::string format;
  for (size_t i = 0; i < importer.GetImporterCount(); ++i) {
    Assimp::BaseImporter *reader = importer.GetImporter(i);
    if (!reader) continue;
    std::set<std::string> extensions;
    reader->GetExtensionList(extensions);
    for (const std::string &extension : extensions) {
      const std::string ending = "." + extension;
      if (ending.size() <= name.size() &&
          std::equal(ending.rbegin(), ending.rend(), name.rbegin(),
                     [](char a, char b) {
                       return std::tolower(static_cast<unsigned char>(a)) ==
                              std::tolower(static_cast<unsigned char>(b));
                     })) {
        claiming.push_back(reader);
        if (reader->GetInfo())
          format += (format.empty() ? "" : ", ") +
                    std::string(reader->GetInfo()->mName);
        break;
      }
    }
  }
  if (claiming.size() == 1)
    return;  // Assimp reads it with that one, no fallback
  for (Assimp::BaseImporter *reader : claiming)
    if (reader->CanRead(path.string(), importer.GetIOHandler(), true)) return;
  throw Error("the content is not a " + LowerExtension(path) +
                  " file (none of the readers for the extension recognises it" +
                  (format.empty() ? std::string() : ": " + format) + ")",
              path);
}

// Texture paths in the files may use backslashes.
fs::path CleanTexturePath(const std::string &name) {
  std::string cleaned = name;
  for (char &c : cleaned)
    if (c == '\\') c = '/';
  return fs::path(cleaned);
}

Material ReadMaterial(const aiScene &scene, const aiMaterial &source,
                      const fs::path &path, const MeshReadOptions &options) {
  Material material;
  aiString name;
  if (source.Get(AI_MATKEY_NAME, name) == AI_SUCCESS)
    material.name = name.C_Str();
  aiColor4D color;
  if (source.Get(AI_MATKEY_BASE_COLOR, color) == AI_SUCCESS ||
      source.Get(AI_MATKEY_COLOR_DIFFUSE, color) == AI_SUCCESS)
    material.diffuse_color = Eigen::Vector3f(color.r, color.g, color.b)
                                 .cwiseMax(0.0f)
                                 .cwiseMin(1.0f);
  aiString texture_name;
  bool has_texture = false;
  for (aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE})
    if (!has_texture && source.GetTextureCount(type) > 0 &&
        source.GetTexture(type, 0, &texture_name) == AI_SUCCESS)
      has_texture = true;
  if (!has_texture || texture_name.length == 0) return material;

  if (const aiTexture *embedded = scene.GetEmbeddedTexture(texture_name.C_Str())) {
    if (!options.load_textures) return material;
    cv::Mat texture;
    if (embedded->mHeight == 0) {  // compressed (PNG, JPEG, ...) in memory
      const cv::Mat bytes(1, static_cast<int>(embedded->mWidth), CV_8UC1,
                          const_cast<aiTexel *>(embedded->pcData));
      texture = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } else {  // raw BGRA texels
      const cv::Mat bgra(static_cast<int>(embedded->mHeight),
                         static_cast<int>(embedded->mWidth), CV_8UC4,
                         const_cast<aiTexel *>(embedded->pcData));
      cv::Mat bgr(bgra.rows, bgra.cols, CV_8UC3);
      for (int y = 0; y < bgra.rows; ++y)
        for (int x = 0; x < bgra.cols; ++x) {
          const cv::Vec4b &p = bgra.at<cv::Vec4b>(y, x);
          bgr.at<cv::Vec3b>(y, x) = {p[0], p[1], p[2]};
        }
      texture = bgr;
    }
    if (texture.empty())
      KINETRACK_LOG(kWarning)
          << path.string() << ": the embedded texture of material '"
          << material.name << "' cannot be decoded; using its colour";
    material.diffuse_texture = texture;
    return material;
  }
  material.diffuse_texture_path =
      (path.parent_path() / CleanTexturePath(texture_name.C_Str()))
          .lexically_normal();
  if (options.load_textures) internal::LoadDiffuseTexture(path, &material);
  return material;
}

#endif  // KINETRACK_HAVE_ASSIMP

}  // namespace

namespace internal {

void LoadDiffuseTexture(const fs::path &mesh_path, Material *material) {
  material->diffuse_texture =
      cv::imread(material->diffuse_texture_path.string(), cv::IMREAD_COLOR);
  if (material->diffuse_texture.empty())
    KINETRACK_LOG(kWarning)
        << mesh_path.string() << ": texture "
        << material->diffuse_texture_path.string() << " of material '"
        << material->name << "' cannot be read; using its colour";
}

// Assimp splits a vertex wherever its texture coordinates or colours differ
// (texture seams); as in kinetrack's OBJ reader, a vertex is a position, with
// texture coordinates per triangle corner, so that normals stay smooth across
// seams. Positions equal bit for bit are merged (the first colour is kept).
void MergeVerticesByPosition(Mesh *mesh) {
  struct PositionHash {
    size_t operator()(const std::array<uint32_t, 3> &p) const {
      return (static_cast<size_t>(p[0]) * 73856093u) ^
             (static_cast<size_t>(p[1]) * 19349663u) ^
             (static_cast<size_t>(p[2]) * 83492791u);
    }
  };
  std::unordered_map<std::array<uint32_t, 3>, int, PositionHash> index_of;
  index_of.reserve(mesh->vertices.size());
  std::vector<int> remap(mesh->vertices.size());
  std::vector<Eigen::Vector3f> vertices, colors;
  const bool with_colors = mesh->vertex_colors.size() == mesh->vertices.size();
  for (size_t i = 0; i < mesh->vertices.size(); ++i) {
    std::array<uint32_t, 3> key{};
    for (int k = 0; k < 3; ++k) {
      const float value = mesh->vertices[i][k] == 0.0f ? 0.0f  // -0 == 0
                                                        : mesh->vertices[i][k];
      std::memcpy(&key[k], &value, sizeof(float));
    }
    const auto [it, inserted] =
        index_of.emplace(key, static_cast<int>(vertices.size()));
    if (inserted) {
      vertices.push_back(mesh->vertices[i]);
      if (with_colors) colors.push_back(mesh->vertex_colors[i]);
    }
    remap[i] = it->second;
  }
  for (auto &triangle : mesh->triangles)
    for (int &index : triangle) index = remap[index];
  mesh->vertices = std::move(vertices);
  mesh->vertex_colors = std::move(colors);
}

}  // namespace internal

namespace {
template <typename T>
void AppendBytes(std::string *bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes->append(raw, sizeof(T));
}
}  // namespace

void WritePlyMesh(const Mesh &mesh, const fs::path &path, float scale) {
  const bool colors = mesh.vertex_colors.size() == mesh.vertices.size();
  std::string bytes = "ply\nformat binary_little_endian 1.0\ncomment written "
                      "by kinetrack\nelement vertex " +
                      std::to_string(mesh.vertices.size()) +
                      "\nproperty float x\nproperty float y\nproperty float z\n";
  if (colors)
    bytes += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  bytes += "element face " + std::to_string(mesh.triangles.size()) +
           "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) AppendBytes(&bytes, scale * mesh.vertices[i][k]);
    if (colors)
      for (int k = 0; k < 3; ++k)
        AppendBytes<uint8_t>(&bytes, static_cast<uint8_t>(std::lround(
                                         255.0f * mesh.vertex_colors[i][k])));
  }
  for (const auto &triangle : mesh.triangles) {
    AppendBytes<uint8_t>(&bytes, 3);
    for (int index : triangle) AppendBytes<int32_t>(&bytes, index);
  }
  WriteFileAtomically(path, bytes);
}

void WriteStlMesh(const Mesh &mesh, const fs::path &path, float scale) {
  std::string bytes = "binary STL written by kinetrack";
  bytes.resize(80, ' ');
  AppendBytes<uint32_t>(&bytes, static_cast<uint32_t>(mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3f normal = i < mesh.face_normals.size()
                                       ? mesh.face_normals[i]
                                       : Eigen::Vector3f::Zero();
    for (int k = 0; k < 3; ++k) AppendBytes(&bytes, normal[k]);
    for (int index : mesh.triangles[i])
      for (int k = 0; k < 3; ++k)
        AppendBytes(&bytes, scale * mesh.vertices[index][k]);
    AppendBytes<uint16_t>(&bytes, 0);
  }
  WriteFileAtomically(path, bytes);
}

bool HaveAssimp() { return KINETRACK_HAVE_ASSIMP != 0; }

std::vector<std::string> ReadableMeshExtensions() {
  // Fixed for the process; asking Assimp builds every importer, so once.
  static const std::vector<std::string> extensions = [] {
    std::vector<std::string> list = {".obj", ".ply"};
#if KINETRACK_HAVE_ASSIMP
    Assimp::Importer importer;
    std::string joined;  // "*.3ds;*.obj;*.ply;..."
    importer.GetExtensionList(joined);
    std::istringstream items(joined);
    std::string item;
    while (std::getline(items, item, ';')) {
      if (item.size() > 1 && item[0] == '*') item.erase(0, 1);
      for (char &c : item)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (!item.empty() &&
          std::find(list.begin(), list.end(), item) == list.end())
        list.push_back(item);
    }
    std::sort(list.begin() + 2, list.end());
#endif
    return list;
  }();
  return extensions;
}

Mesh ReadMesh(const fs::path &path, const MeshReadOptions &options) {
  const std::string extension = LowerExtension(path);
  if (extension == ".obj") return ReadObjMesh(path, options);
  if (extension == ".ply") return ReadPlyMesh(path, options);
  CheckReadableFile(path);
  if (!HaveAssimp())
    throw Error("cannot read '" + extension +
                    "' meshes: kinetrack was built without Assimp "
                    "(apt-get install libassimp-dev and rebuild); this build "
                    "reads .obj and .ply only",
                path);
  const std::vector<std::string> extensions = ReadableMeshExtensions();
  if (std::find(extensions.begin(), extensions.end(), extension) ==
      extensions.end())
    throw Error("unknown mesh format '" + extension + "' (expected one of " +
                    JoinedExtensions() + ")",
                path);
  return ReadAssimpMesh(path, options);
}

Mesh ReadAssimpMesh(const fs::path &path, const MeshReadOptions &options) {
#if !KINETRACK_HAVE_ASSIMP
  (void)options;
  throw Error("kinetrack was built without Assimp (apt-get install "
              "libassimp-dev and rebuild)",
              path);
#else
  CheckReadableFile(path);
  // Assimp's PLY reader hung, asked for gigabytes or crashed on malformed
  // files (found by fuzz/mesh_fuzzer, again and again), also where another
  // importer handed PLY content on to it: PLY is read by ReadPlyMesh only.
  if (LowerExtension(path) == ".ply")
    throw Error(
        "PLY files are read by kinetrack's own reader (ReadMesh or "
        "ReadPlyMesh), not through Assimp",
        path);
  if (StartsLikePly(path))
    throw Error("the content is a PLY file, not a '" + LowerExtension(path) +
                    "' file (rename it .ply)",
                path);
  if (LowerExtension(path) == ".off") CheckOffHeader(path);
  Assimp::Importer importer;
  CheckContentMatchesExtension(importer, path);
  // Normals are recomputed from the triangles (as for OBJ); vertices are
  // merged by position below (MergeVerticesByPosition).
  importer.SetPropertyInteger(
      AI_CONFIG_PP_RVC_FLAGS,
      aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  auto failure = [&](const std::string &what) {
    std::string reason = importer.GetErrorString();
    while (!reason.empty() && (reason.back() == '\n' || reason.back() == '\r'))
      reason.pop_back();
    return Error(what + (reason.empty() ? "" : ": " + reason), path);
  };
  // Two stages: the post-processing steps assert (abort the process) on
  // faces without indices, which importers leave for truncated files; such
  // faces are an error here before those steps run.
  const aiScene *scene =
      importer.ReadFile(path.string(), aiProcess_ValidateDataStructure);
  if (!scene) throw failure("could not read mesh");
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh &source = *scene->mMeshes[i];
    for (unsigned f = 0; f < source.mNumFaces; ++f) {
      const aiFace &face = source.mFaces[f];
      bool valid = face.mNumIndices > 0 && face.mIndices;
      for (unsigned k = 0; valid && k < face.mNumIndices; ++k)
        valid = face.mIndices[k] < source.mNumVertices;
      if (!valid)
        throw Error("face " + std::to_string(f + 1) + " of part " +
                        std::to_string(i + 1) +
                        " has no or out-of-range vertex indices (a truncated "
                        "or malformed file)",
                    path);
    }
  }
  scene = importer.ApplyPostProcessing(
      aiProcess_RemoveComponent | aiProcess_Triangulate |
      aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene) throw failure("could not process mesh");

  Mesh mesh;
  for (unsigned m = 0; m < scene->mNumMaterials; ++m)
    mesh.materials.push_back(
        ReadMaterial(*scene, *scene->mMaterials[m], path, options));
  bool any_colors = false, any_texcoords = false;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    any_colors = any_colors || scene->mMeshes[i]->HasVertexColors(0);
    any_texcoords = any_texcoords || scene->mMeshes[i]->HasTextureCoords(0);
  }
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh &source = *scene->mMeshes[i];
    if (!(source.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int vertex_offset = static_cast<int>(mesh.vertices.size());
    const int texcoord_offset = static_cast<int>(mesh.texcoords.size());
    const int material =
        source.mMaterialIndex < mesh.materials.size()
            ? static_cast<int>(source.mMaterialIndex)
            : -1;
    for (unsigned v = 0; v < source.mNumVertices; ++v) {
      const aiVector3D &p = source.mVertices[v];
      const Eigen::Vector3f vertex(p.x, p.y, p.z);
      if (!vertex.allFinite())
        throw Error("vertex " + std::to_string(vertex_offset + v + 1) +
                        " has a non-finite coordinate (NaN or infinity)",
                    path);
      mesh.vertices.push_back(vertex);
      if (any_colors) {
        Eigen::Vector3f color =
            material >= 0 ? mesh.materials[material].diffuse_color
                          : Eigen::Vector3f(0.8f, 0.8f, 0.8f);
        if (source.HasVertexColors(0)) {
          const aiColor4D &c = source.mColors[0][v];
          color = Eigen::Vector3f(c.r, c.g, c.b);
          if (!color.allFinite())
            throw Error("vertex " + std::to_string(vertex_offset + v + 1) +
                            " has a non-finite colour",
                        path);
          color = color.cwiseMax(0.0f).cwiseMin(1.0f);
        }
        mesh.vertex_colors.push_back(color);
      }
      if (source.HasTextureCoords(0)) {
        const aiVector3D &t = source.mTextureCoords[0][v];
        mesh.texcoords.emplace_back(t.x, t.y);
      }
    }
    for (unsigned f = 0; f < source.mNumFaces; ++f) {
      const aiFace &face = source.mFaces[f];
      if (face.mNumIndices != 3) continue;
      std::array<int, 3> triangle{}, texcoord{-1, -1, -1};
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= source.mNumVertices)
          throw Error("a face references vertex " +
                          std::to_string(face.mIndices[k] + 1) +
                          " of a part with " +
                          std::to_string(source.mNumVertices) + " vertices",
                      path);
        triangle[k] = vertex_offset + static_cast<int>(face.mIndices[k]);
        if (source.HasTextureCoords(0))
          texcoord[k] = texcoord_offset + static_cast<int>(face.mIndices[k]);
      }
      mesh.triangles.push_back(triangle);
      if (any_texcoords) mesh.triangle_texcoords.push_back(texcoord);
      mesh.triangle_materials.push_back(material);
    }
  }
  if (mesh.triangles.empty())
    throw Error("mesh file has no triangles (a mesh needs at least one)", path);
  internal::MergeVerticesByPosition(&mesh);
  mesh.ComputeNormals();
  return mesh;
#endif
}

}  // namespace kinetrack
