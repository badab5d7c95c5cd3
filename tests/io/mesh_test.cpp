// SPDX-License-Identifier: MIT
// Meshes in every supported format read as the same solid: the box of
// WriteBoxObj written by hand as PLY (ASCII and binary), STL (ASCII and
// binary), OFF and glTF, checked against its known corners, volume and
// outward faces.
#include <gtest/gtest.h>
#include <kinetrack/build_config.h>
#include <kinetrack/io/mesh.h>
#include <kinetrack/io/obj_mesh.h>
#include <kinetrack/io/ply_mesh.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

constexpr float kX = 0.1f, kY = 0.05f, kZ = 0.025f;  // half sizes
const float kCorners[8][3] = {{-kX, -kY, -kZ}, {kX, -kY, -kZ}, {kX, kY, -kZ},
                              {-kX, kY, -kZ},  {-kX, -kY, kZ}, {kX, -kY, kZ},
                              {kX, kY, kZ},    {-kX, kY, kZ}};
// Twelve triangles, counterclockwise seen from outside (0-based).
const int kTriangles[12][3] = {{0, 3, 2}, {0, 2, 1}, {4, 5, 6}, {4, 6, 7},
                               {0, 1, 5}, {0, 5, 4}, {1, 2, 6}, {1, 6, 5},
                               {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};

void WriteBinaryFile(const fs::path &path, const std::string &bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <typename T>
void Append(std::string *bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes->append(raw, sizeof(T));
}

std::string AsciiPly(bool with_colors) {
  std::ostringstream out;
  out << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\n"
         "property float y\nproperty float z\n";
  if (with_colors)
    out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out << "element face 12\nproperty list uchar int vertex_indices\n"
         "end_header\n";
  for (int i = 0; i < 8; ++i) {
    out << kCorners[i][0] << " " << kCorners[i][1] << " " << kCorners[i][2];
    if (with_colors) out << " " << 30 * i << " " << 255 - 30 * i << " 51";
    out << "\n";
  }
  for (const auto &t : kTriangles)
    out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return out.str();
}

std::string BinaryPly() {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 8\n"
      "property float x\nproperty float y\nproperty float z\n"
      "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto &c : kCorners)
    for (int k = 0; k < 3; ++k) Append(&bytes, c[k]);
  for (const auto &t : kTriangles) {
    Append<uint8_t>(&bytes, 3);
    for (int k = 0; k < 3; ++k) Append<int32_t>(&bytes, t[k]);
  }
  return bytes;
}

Eigen::Vector3f Corner(int i) {
  return {kCorners[i][0], kCorners[i][1], kCorners[i][2]};
}

Eigen::Vector3f FaceNormal(const int t[3]) {
  return (Corner(t[1]) - Corner(t[0]))
      .cross(Corner(t[2]) - Corner(t[0]))
      .normalized();
}

std::string AsciiStl() {
  std::ostringstream out;
  out << "solid box\n";
  for (const auto &t : kTriangles) {
    const Eigen::Vector3f n = FaceNormal(t);
    out << " facet normal " << n.x() << " " << n.y() << " " << n.z()
        << "\n  outer loop\n";
    for (int k = 0; k < 3; ++k)
      out << "   vertex " << kCorners[t[k]][0] << " " << kCorners[t[k]][1]
          << " " << kCorners[t[k]][2] << "\n";
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid box\n";
  return out.str();
}

std::string BinaryStl() {
  std::string bytes(80, ' ');  // header; must not start with "solid"
  Append<uint32_t>(&bytes, 12);
  for (const auto &t : kTriangles) {
    const Eigen::Vector3f n = FaceNormal(t);
    for (int k = 0; k < 3; ++k) Append(&bytes, n[k]);
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) Append(&bytes, kCorners[t[v]][k]);
    Append<uint16_t>(&bytes, 0);
  }
  return bytes;
}

std::string Off() {
  std::ostringstream out;
  out << "OFF\n8 12 0\n";
  for (const auto &c : kCorners) out << c[0] << " " << c[1] << " " << c[2] << "\n";
  for (const auto &t : kTriangles)
    out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return out.str();
}

std::string Base64(const std::string &bytes) {
  static const char *kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t chunk = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) chunk |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) chunk |= static_cast<uint8_t>(bytes[i + 2]);
    out += kAlphabet[(chunk >> 18) & 63];
    out += kAlphabet[(chunk >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(chunk >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[chunk & 63] : '=';
  }
  return out;
}

// glTF 2.0 with the buffer embedded as a data URI; the node moves the box
// by `translation` (applied by the reader).
// The box's corners (float) and triangle indices (uint16), as glTF's buffer.
std::string GltfBuffer() {
  std::string buffer;
  for (const auto &c : kCorners)
    for (int k = 0; k < 3; ++k) Append(&buffer, c[k]);
  for (const auto &t : kTriangles)
    for (int k = 0; k < 3; ++k) Append<uint16_t>(&buffer, t[k]);
  return buffer;
}

std::string Gltf(const Eigen::Vector3f &translation) {
  const std::string buffer = GltfBuffer();
  std::ostringstream out;
  out << R"({"asset": {"version": "2.0"}, "scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0, "translation": [)"
      << translation.x() << ", " << translation.y() << ", " << translation.z()
      << R"(]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "buffers": [{"byteLength": )"
      << buffer.size()
      << R"(, "uri": "data:application/octet-stream;base64,)" << Base64(buffer)
      << R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96},
                  {"buffer": 0, "byteOffset": 96, "byteLength": 72}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8,
                 "type": "VEC3", "min": [)"
      << -kX << ", " << -kY << ", " << -kZ << R"(], "max": [)" << kX << ", "
      << kY << ", " << kZ << R"(]},
                {"bufferView": 1, "componentType": 5123, "count": 36,
                 "type": "SCALAR"}]
})";
  return out.str();
}

// The same glTF in the binary container: a 12-byte header, the JSON chunk
// (padded with spaces to four bytes) without the buffer's URI, and the
// buffer as the BIN chunk.
std::string Glb(const Eigen::Vector3f &translation) {
  std::string json = Gltf(translation);
  const size_t uri = json.find(R"(, "uri": ")");
  json.erase(uri, json.find('"', uri + 10) + 1 - uri);
  while (json.size() % 4 != 0) json += ' ';
  std::string buffer = GltfBuffer();
  while (buffer.size() % 4 != 0) buffer += '\0';
  std::string glb = "glTF";
  Append<uint32_t>(&glb, 2);
  Append<uint32_t>(
      &glb, static_cast<uint32_t>(12 + 8 + json.size() + 8 + buffer.size()));
  Append<uint32_t>(&glb, static_cast<uint32_t>(json.size()));
  Append<uint32_t>(&glb, 0x4E4F534Au);  // "JSON"
  glb += json;
  Append<uint32_t>(&glb, static_cast<uint32_t>(buffer.size()));
  Append<uint32_t>(&glb, 0x004E4942u);  // "BIN\0"
  return glb + buffer;
}

// The signed volume of a closed mesh (divergence theorem): positive when
// every face is counterclockwise seen from outside.
float SignedVolume(const Mesh &mesh) {
  double volume = 0.0;
  for (const auto &t : mesh.triangles)
    volume += mesh.vertices[t[0]].dot(
                  mesh.vertices[t[1]].cross(mesh.vertices[t[2]])) /
              6.0;
  return static_cast<float>(volume);
}

// The box's 8 corners, 12 triangles, its volume with outward faces.
::testing::AssertionResult IsTheBox(const Mesh &mesh,
                                    const Eigen::Vector3f &offset = {0, 0, 0}) {
  if (mesh.vertices.size() != 8u || mesh.triangles.size() != 12u)
    return ::testing::AssertionFailure()
           << mesh.vertices.size() << " vertices and " << mesh.triangles.size()
           << " triangles (expected 8 and 12)";
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f corner = Corner(i) + offset;
    const bool found =
        std::any_of(mesh.vertices.begin(), mesh.vertices.end(),
                    [&](const Eigen::Vector3f &v) {
                      return (v - corner).norm() < 1e-6f;
                    });
    if (!found)
      return ::testing::AssertionFailure()
             << "corner " << corner.transpose() << " is missing";
  }
  Mesh centred = mesh;
  for (auto &v : centred.vertices) v -= offset;
  const float volume = SignedVolume(centred);
  const float expected = 8.0f * kX * kY * kZ;
  if (std::abs(volume - expected) > 1e-3f * expected)
    return ::testing::AssertionFailure()
           << "signed volume " << volume << " (expected " << expected
           << "; negative: faces wound clockwise)";
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    if (mesh.vertex_normals[i].dot(mesh.vertices[i] - offset) <= 0.0f)
      return ::testing::AssertionFailure()
             << "vertex normal " << i << " points inwards";
  return ::testing::AssertionSuccess();
}

TEST(Mesh, ObjIsReadByItsOwnLoaderWithoutAssimp) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.OBJ", 2 * kX, 2 * kY, 2 * kZ);
  EXPECT_TRUE(IsTheBox(ReadMesh(dir / "box.OBJ")));
  const std::vector<std::string> extensions = ReadableMeshExtensions();
  ASSERT_GE(extensions.size(), 2u);
  EXPECT_EQ(extensions[0], ".obj");
  EXPECT_EQ(extensions[1], ".ply");
}

// The box as BOP and MeshLab write it: big-endian binary, quads, float
// colours, per-vertex texture coordinates or per-face "texcoord" lists and a
// TextureFile comment, faces before vertices; all read by kinetrack's own
// PLY reader (no Assimp needed).
const int kQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                          {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

template <typename T>
void AppendBigEndian(std::string *bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  std::reverse(raw, raw + sizeof(T));
  bytes->append(raw, sizeof(T));
}

TEST(Mesh, PlyReaderReadsTheVariantsBopAndMeshLabWrite) {
  const fs::path dir = testing::CreateTestDir();
  // Big-endian, double coordinates, ushort colours, quads with an int count.
  std::string big =
      "ply\r\nformat binary_big_endian 1.0\r\ncomment made by hand\r\n"
      "obj_info test\r\nelement vertex 8\r\nproperty double x\r\n"
      "property double y\r\nproperty double z\r\nproperty float nx\r\n"
      "property ushort red\r\nproperty ushort green\r\nproperty ushort "
      "blue\r\nelement face 6\r\nproperty list int uint vertex_indices\r\n"
      "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
      "end_header\r\n";
  for (int i = 0; i < 8; ++i) {
    for (int k = 0; k < 3; ++k) AppendBigEndian<double>(&big, kCorners[i][k]);
    AppendBigEndian<float>(&big, 0.0f);
    AppendBigEndian<uint16_t>(&big, static_cast<uint16_t>(65535 * i / 7));
    AppendBigEndian<uint16_t>(&big, 0);
    AppendBigEndian<uint16_t>(&big, 65535);
  }
  for (const auto &q : kQuads) {
    AppendBigEndian<int32_t>(&big, 4);
    for (int k = 0; k < 4; ++k) AppendBigEndian<uint32_t>(&big, q[k]);
  }
  AppendBigEndian<int32_t>(&big, 0);
  AppendBigEndian<int32_t>(&big, 1);
  WriteBinaryFile(dir / "big.ply", big);
  const Mesh from_big = ReadPlyMesh(dir / "big.ply");
  EXPECT_TRUE(IsTheBox(from_big));
  ASSERT_EQ(from_big.vertex_colors.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    const auto match =
        std::find_if(from_big.vertices.begin(), from_big.vertices.end(),
                     [&](const Eigen::Vector3f &v) {
                       return (v - Corner(i)).norm() < 1e-6f;
                     });
    const size_t v = match - from_big.vertices.begin();
    EXPECT_NEAR(from_big.vertex_colors[v].x(), i / 7.0f, 1e-4f);
    EXPECT_NEAR(from_big.vertex_colors[v].z(), 1.0f, 1e-6f);
  }
  EXPECT_TRUE(from_big.materials.empty());

  // ASCII, faces first, per-face texture coordinates and a texture file.
  std::ostringstream faces_first;
  faces_first << "ply\nformat ascii 1.0\ncomment TextureFile box texture.png\n"
                 "element face 6\nproperty list uchar int vertex_indices\n"
                 "property list uchar float texcoord\nelement vertex 8\n"
                 "property float x\nproperty float y\nproperty float z\n"
                 "end_header\n";
  for (int f = 0; f < 6; ++f) {
    faces_first << "4";
    for (int k = 0; k < 4; ++k) faces_first << " " << kQuads[f][k];
    faces_first << " 8";
    for (int k = 0; k < 4; ++k)
      faces_first << " " << 0.1f * f << " " << 0.25f * k;
    faces_first << "\n";
  }
  for (const auto &c : kCorners)
    faces_first << (c[0] >= 0 ? "+" : "") << c[0] << "\t" << c[1] << " " << c[2]
                << "\n";
  WriteTextFile(dir / "faces_first.ply", faces_first.str());
  const Mesh textured = ReadMesh(dir / "faces_first.ply");
  EXPECT_TRUE(IsTheBox(textured));
  ASSERT_EQ(textured.materials.size(), 1u);
  EXPECT_EQ(textured.materials[0].diffuse_texture_path,
            dir / "box texture.png");
  ASSERT_EQ(textured.triangle_texcoords.size(), 12u);
  ASSERT_EQ(textured.triangle_materials.size(), 12u);
  EXPECT_EQ(textured.triangle_materials[0], 0);
  // Triangle 2 is the second half of quad 0: corners 0, 2, 3 of it.
  const auto &corners = textured.triangle_texcoords[1];
  EXPECT_TRUE(
      textured.texcoords[corners[1]].isApprox(Eigen::Vector2f(0.0f, 0.5f)));
  EXPECT_TRUE(
      textured.texcoords[corners[2]].isApprox(Eigen::Vector2f(0.0f, 0.75f)));
  const auto &last = textured.triangle_texcoords[11];
  EXPECT_TRUE(
      textured.texcoords[last[0]].isApprox(Eigen::Vector2f(0.5f, 0.0f)));

  // Per-vertex texture coordinates (BOP's texture_u / texture_v).
  std::ostringstream per_vertex;
  per_vertex << "ply\nformat ascii 1.0\ncomment TextureFile tex.png\n"
                "element vertex 8\nproperty float x\nproperty float y\n"
                "property float z\nproperty float texture_u\nproperty float "
                "texture_v\nelement face 12\nproperty list uchar int "
                "vertex_index\nend_header\n";
  for (int i = 0; i < 8; ++i)
    per_vertex << kCorners[i][0] << " " << kCorners[i][1] << " "
               << kCorners[i][2] << " " << 0.125f * i << " "
               << 1.0f - 0.125f * i << "\n";
  for (const auto &t : kTriangles)
    per_vertex << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  WriteTextFile(dir / "per_vertex.ply", per_vertex.str());
  const Mesh uv = ReadMesh(dir / "per_vertex.ply");
  EXPECT_TRUE(IsTheBox(uv));
  ASSERT_EQ(uv.triangle_texcoords.size(), 12u);
  for (size_t t = 0; t < 12; ++t)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2f &coordinate =
          uv.texcoords[uv.triangle_texcoords[t][k]];
      const int corner = kTriangles[t][k];
      EXPECT_TRUE(coordinate.isApprox(
          Eigen::Vector2f(0.125f * corner, 1.0f - 0.125f * corner)))
          << t << " " << k;
    }
  EXPECT_EQ(uv.materials.size(), 1u);

  // Bad values, each one clear error.
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  const struct {
    const char *name, *body, *expected;
  } kBad[] = {
      {"word.ply", "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n",
       "PLY vertex 2 of 3, property 'y': 'zero' is not a number"},
      {"index.ply", "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
       "references vertex 3 of 3"},
      {"negative.ply", "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
       "vertex index -1 is negative"},
      {"fraction.ply", "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
       "'1.5' is not a whole number"},
      {"huge_coordinate.ply", "0 0 0\n1e300 0 0\n0 1 0\n3 0 1 2\n",
       "PLY vertex 2 of 3: a non-finite or out-of-range coordinate"},
      {"line.ply", "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "has no triangles"},
  };
  for (const auto &bad : kBad) {
    WriteTextFile(dir / bad.name, head + bad.body);
    EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / bad.name); },
                                      {bad.name, bad.expected}))
        << bad.name;
  }
  WriteTextFile(dir / "no_properties.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nelement face 1\n"
                "end_header\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { ReadMesh(dir / "no_properties.ply"); },
                            {"no_properties.ply",
                             "element 'vertex' (header line 3) has 3 entries "
                             "but no properties"}));
  WriteTextFile(dir / "same_property.ply",
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                "property float x\nend_header\n0 0\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "same_property.ply"); },
      {"same_property.ply", "declares a second property 'x'"}));
}

#if KINETRACK_HAVE_ASSIMP

TEST(Mesh, EveryFormatReadsAsTheSameSolid) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "box.ply", AsciiPly(false));
  WriteBinaryFile(dir / "binary.ply", BinaryPly());
  WriteTextFile(dir / "box.stl", AsciiStl());
  WriteBinaryFile(dir / "binary.STL", BinaryStl());
  WriteTextFile(dir / "box.off", Off());
  WriteTextFile(dir / "box.gltf", Gltf(Eigen::Vector3f::Zero()));
  WriteBinaryFile(dir / "box.GLB", Glb(Eigen::Vector3f::Zero()));
  for (const char *name : {"box.ply", "binary.ply", "box.stl", "binary.STL",
                           "box.off", "box.gltf", "box.GLB"}) {
    const Mesh mesh = ReadMesh(dir / name);
    EXPECT_TRUE(IsTheBox(mesh)) << name;
    EXPECT_TRUE(mesh.vertex_colors.empty()) << name;
  }
  // The OBJ loader and Assimp agree on an OBJ file.
  testing::WriteBoxObj(dir / "box.obj", 2 * kX, 2 * kY, 2 * kZ);
  EXPECT_TRUE(IsTheBox(ReadAssimpMesh(dir / "box.obj")));
  const std::vector<std::string> extensions = ReadableMeshExtensions();
  for (const char *extension : {".ply", ".stl", ".gltf", ".glb", ".dae",
                                ".off", ".3ds", ".fbx"})
    EXPECT_NE(std::find(extensions.begin(), extensions.end(), extension),
              extensions.end())
        << extension;
}

TEST(Mesh, WrittenPlyAndStlReadBackAsTheSameSolid) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "colored.ply", AsciiPly(true));
  const Mesh mesh = ReadMesh(dir / "colored.ply");
  WritePlyMesh(mesh, dir / "millimetres.ply", 1000.0f);
  WriteStlMesh(mesh, dir / "copy.stl");
  Mesh from_ply = ReadMesh(dir / "millimetres.ply");
  from_ply.Scale(0.001f);
  EXPECT_TRUE(IsTheBox(from_ply));
  ASSERT_EQ(from_ply.vertex_colors.size(), mesh.vertex_colors.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v)
    EXPECT_TRUE(from_ply.vertex_colors[v].isApprox(mesh.vertex_colors[v],
                                                   1.0f / 255.0f));
  EXPECT_TRUE(IsTheBox(ReadMesh(dir / "copy.stl")));
}

TEST(Mesh, NodeTransformsAreApplied) {
  const fs::path dir = testing::CreateTestDir();
  const Eigen::Vector3f offset(0.5f, -0.25f, 1.0f);
  WriteTextFile(dir / "moved.gltf", Gltf(offset));
  EXPECT_TRUE(IsTheBox(ReadMesh(dir / "moved.gltf"), offset));
}

TEST(Mesh, VertexColoursAreReadWrittenAndShadeTheSurface) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "colored.ply", AsciiPly(true));
  const Mesh mesh = ReadMesh(dir / "colored.ply");
  ASSERT_EQ(mesh.vertex_colors.size(), mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    int corner = -1;
    for (int i = 0; i < 8; ++i)
      if ((mesh.vertices[v] - Corner(i)).norm() < 1e-6f) corner = i;
    ASSERT_GE(corner, 0);
    const Eigen::Vector3f expected(30 * corner / 255.0f,
                                   (255 - 30 * corner) / 255.0f, 0.2f);
    EXPECT_TRUE(mesh.vertex_colors[v].isApprox(expected, 1e-4f))
        << mesh.vertex_colors[v].transpose() << " vs " << expected.transpose();
  }
  // Through OBJ ("v x y z r g b") and back.
  WriteObjMesh(mesh, dir / "copy.obj");
  const Mesh copy = ReadObjMesh(dir / "copy.obj");
  ASSERT_EQ(copy.vertex_colors.size(), copy.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v)
    EXPECT_TRUE(copy.vertex_colors[v].isApprox(mesh.vertex_colors[v], 1e-5f));
  EXPECT_TRUE(ReadObjMesh([&] {
                testing::WriteBoxObj(dir / "plain.obj", 1, 1, 1);
                return dir / "plain.obj";
              }())
                  .vertex_colors.empty());
}

TEST(Mesh, BadFilesAreOneClearError) {
  const fs::path dir = testing::CreateTestDir();
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "missing.ply"); },
                                    {"missing.ply", "does not exist"}));
  WriteTextFile(dir / "box.xyz123", "1 2 3\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "box.xyz123"); },
                                    {"box.xyz123", "unknown mesh format",
                                     ".obj", ".ply", ".stl"}));
  std::string truncated = AsciiPly(false);
  truncated.resize(truncated.size() / 2);
  WriteTextFile(dir / "truncated.ply", truncated);
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "truncated.ply"); },
                                    {"truncated.ply"}));
  std::string nan_ply = AsciiPly(false);
  nan_ply.replace(nan_ply.find("end_header\n") + 11, 4, "nan ");
  WriteTextFile(dir / "nan.ply", nan_ply);
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "nan.ply"); },
                                    {"nan.ply"}));
  WriteTextFile(dir / "empty.stl", "solid empty\nendsolid empty\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "empty.stl"); },
                                    {"empty.stl"}));
  fs::create_directories(dir / "folder.ply");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "folder.ply"); },
                                    {"folder.ply", "directory"}));
  // Found by fuzz/mesh_fuzzer: Assimp loops forever on a PLY header
  // without end_header.
  std::string headless = AsciiPly(false);
  headless.erase(headless.find("end_header"), 10);
  WriteTextFile(dir / "no_end_header.ply", headless.substr(0, 150));
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "no_end_header.ply"); },
      {"no_end_header.ply", "no end_header"}));
  // Found by fuzz/mesh_fuzzer (2026-12-20): Assimp also loops forever when
  // end_header runs into the data ("end_headerA5 0 0 255 ...").
  std::string glued = AsciiPly(false);
  glued.erase(glued.find("end_header") + 10, 1);
  WriteTextFile(dir / "glued.ply", glued);
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "glued.ply"); },
      {"glued.ply", "header line 9 ('end_header-0.1", "is not a PLY header"}));
  // ... and under another extension (found by fuzz/mesh_fuzzer: Assimp
  // falls back to its PLY reader for PLY text in a .glb file).
  std::string mangled = AsciiPly(false);
  mangled.replace(mangled.find("end_header"), 4, "\xec\xec\xec\xec");
  WriteTextFile(dir / "ply_text.glb", mangled);
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "ply_text.glb"); },
                                    {"ply_text.glb",
                                     "the content is a PLY file, not a "
                                     "'.glb' file"}));
  std::string crlf = AsciiPly(false);
  crlf.insert(crlf.find("end_header") + 10, "\r");
  WriteTextFile(dir / "crlf.ply", crlf);
  WriteTextFile(dir / "valid.ply", AsciiPly(false));
  EXPECT_EQ(ReadMesh(dir / "crlf.ply").triangles.size(),
            ReadMesh(dir / "valid.ply").triangles.size());
  std::string bad_property = AsciiPly(false);
  bad_property.replace(bad_property.find("property float y"), 16, "prt y");
  WriteTextFile(dir / "bad_property.ply", bad_property);
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "bad_property.ply"); },
      {"bad_property.ply", "header line 5 ('prt y') is not a PLY header"}));
  // Found by fuzz/mesh_fuzzer (2026-12-21): Assimp allocates the counts of
  // an OFF header before reading (a 100-byte file asked for 53 GB), and
  // reserves PLY's element counts: counts the file cannot hold are errors.
  WriteTextFile(dir / "huge.off",
                "OFF\n2000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "huge.off"); },
      {"huge.off", "declares 2000000000 vertices", "more than a file"}));
  WriteTextFile(dir / "digits.off",
                std::string(40, '1') + "\r" + std::string(40, '1') + "v ste\r");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "digits.off"); },
                                    {"digits.off", "OFF header declares"}));
  // Found by the CI fuzz step: digits run into other bytes.
  WriteTextFile(dir / "glued_count.off",
                "6\n333333333333333\xd7"
                "333\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { ReadMesh(dir / "glued_count.off"); },
                            {"glued_count.off", "OFF header declares"}));
  WriteTextFile(dir / "many_faces.off",
                "OFF 3 900000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "many_faces.off"); },
                                    {"many_faces.off", "900000000 faces"}));
  // Found by fuzz/mesh_fuzzer (2026-12-22): a count right after the keyword
  // ("OFF777...": Assimp looped over the wrapped-around count for minutes).
  WriteTextFile(dir / "glued_keyword.off",
                "OFF" + std::string(90, '7') + "\n3 10 5\n3 0 1 2\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { ReadMesh(dir / "glued_keyword.off"); },
                            {"glued_keyword.off", "OFF header declares"}));
  WriteTextFile(dir / "glued_keyword_small.off",
                "OFF3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NO_THROW(ReadMesh(dir / "glued_keyword_small.off"));
  // ... and a .glb that is no glTF: Assimp's fallback handed it to its
  // Quick3D reader, which asked for 900 GB.
  WriteTextFile(dir / "quick3d.glb", "quick3dsK1dae \x03 02(0\n\xcd");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "quick3d.glb"); },
      {"quick3d.glb", "the content is not a .glb file", "glTF"}));
  WriteTextFile(dir / "text.gltf", "solid t\nendsolid t\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "text.gltf"); },
                                    {"text.gltf", "not a .gltf file"}));
  WriteTextFile(dir / "triangle.off",
                "OFF\n# a comment\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(ReadMesh(dir / "triangle.off").triangles.size(), 1u);
  std::string huge_ply = AsciiPly(false);
  const size_t count = huge_ply.find("element vertex ") + 15;
  huge_ply.replace(count, huge_ply.find('\n', count) - count, "999999999");
  WriteTextFile(dir / "huge.ply", huge_ply);
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "huge.ply"); },
      {"huge.ply", "declares 999999999 vertex elements"}));
  // Found by fuzz/mesh_fuzzer (2026-12-22): a list count larger than its
  // line holds (Assimp read 2222222222222222 entries: gigabytes, minutes);
  // to kinetrack's reader the body is a sequence of values, lines or not.
  WriteTextFile(dir / "long_list.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                "property float y\nproperty float z\nelement face 1\n"
                "property list uchar int vertex_indices\nend_header\n"
                "0 0 0\n\n1 0 0\n2222222222222222\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { ReadMesh(dir / "long_list.ply"); },
                            {"long_list.ply",
                             "PLY vertex 3 of 3, property 'y': the file "
                             "ends here (truncated)"}));
  // ... and past the end: Assimp reads the last line again for each element
  // left, so a file without its faces had its last vertex line read as one.
  WriteTextFile(dir / "no_faces.ply",
                "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                "property float y\nproperty float z\nelement face 1\n"
                "property list uchar int vertex_indices\nend_header\n"
                "0 0 0\n511111111111 1 2\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { ReadMesh(dir / "no_faces.ply"); },
                            {"no_faces.ply",
                             "PLY face 1 of 1, property 'vertex_indices': "
                             "the file ends here"}));
  // A NUL byte in an ASCII body (Assimp took the digits after one for a
  // face's count).
  WriteTextFile(dir / "nul.ply",
                std::string("ply\nformat ascii 1.0\nelement vertex 1\n"
                            "property float x\nelement face 1\n"
                            "property list uchar int vertex_indices\n"
                            "end_header\n0 ") +
                    std::string(1, '\0') + "99999999999\n3 0 0 0\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { ReadMesh(dir / "nul.ply"); },
                            {"nul.ply", "ASCII PLY body holds a NUL byte"}));
  // ... and two elements of one name (two "vertex" elements left Assimp's
  // scene broken; freeing it crashed the process).
  WriteTextFile(dir / "two_vertex_elements.ply",
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                "element vertex 1\nproperty float y\nend_header\n0\n0\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadMesh(dir / "two_vertex_elements.ply"); },
      {"two_vertex_elements.ply",
       "PLY header line 5 ('element vertex 1') declares a second element "
       "'vertex'"}));
  // The same in binary: a face whose int count is 2^31 - 1.
  std::string binary = BinaryPly();
  binary.replace(binary.find("uchar int"), 9, "int int");
  const size_t body = binary.find("end_header\n") + 11;
  std::string long_binary = binary.substr(0, body + 8 * 12);
  Append<int32_t>(&long_binary, 0x7fffffff);
  for (int k = 0; k < 3; ++k) Append<int32_t>(&long_binary, k);
  WriteBinaryFile(dir / "long_list_binary.ply", long_binary);
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { ReadMesh(dir / "long_list_binary.ply"); },
                            {"long_list_binary.ply",
                             "PLY face 1 of 12, property 'vertex_indices': "
                             "the list declares 2147483647 entries, more "
                             "than the rest of the file holds (3;"}));
  WriteTextFile(dir / "not.ply", "solid box\nendsolid box\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "not.ply"); },
                                    {"not.ply", "not a PLY file"}));
  WriteTextFile(dir / "points.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                "property float y\nproperty float z\nend_header\n0 0 0\n1 0 "
                "0\n0 1 0\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "points.ply"); },
                                    {"points.ply"}));
}

#else

TEST(Mesh, OtherFormatsNeedAssimpAndSaySo) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "box.stl", AsciiStl());
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadMesh(dir / "box.stl"); },
                                    {"box.stl", "without Assimp"}));
}

#endif  // KINETRACK_HAVE_ASSIMP

}  // namespace
}  // namespace kinetrack
