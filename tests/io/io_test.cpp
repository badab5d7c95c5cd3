// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/obj_mesh.h>

#include <opencv2/core.hpp>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

TEST(ObjMesh, ReadsAndTriangulatesBox) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.2f, 0.1f, 0.05f);
  const Mesh mesh = ReadObjMesh(dir / "box.obj");
  EXPECT_EQ(mesh.vertices.size(), 8u);
  EXPECT_EQ(mesh.triangles.size(), 12u);  // 6 quads
  const Eigen::Vector3f sizes = mesh.Bounds().sizes();
  EXPECT_NEAR(sizes.x(), 0.2f, 1e-6f);
  EXPECT_NEAR(sizes.z(), 0.05f, 1e-6f);
  // Counterclockwise faces of a convex body centred at the origin have
  // outward normals: each face normal points away from the centre.
  for (const auto &t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]],
                          c = mesh.vertices[t[2]];
    const Eigen::Vector3f normal = (b - a).cross(c - a);
    EXPECT_GT(normal.dot((a + b + c) / 3.0f), 0.0f);
  }
  // Vertex normals of a box corner point along the corner's diagonal.
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    EXPECT_NEAR(mesh.vertex_normals[i].norm(), 1.0f, 1e-5f);
    EXPECT_GT(mesh.vertex_normals[i].dot(mesh.vertices[i]), 0.0f);
  }
}

TEST(ObjMesh, FlipWindingAndScale) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 2.0f, 2.0f, 2.0f);
  Mesh mesh = ReadObjMesh(dir / "box.obj");
  const auto first = mesh.triangles[0];
  mesh.FlipWinding();
  EXPECT_EQ(mesh.triangles[0][0], first[2]);
  EXPECT_EQ(mesh.triangles[0][2], first[0]);
  mesh.Scale(0.001f);
  EXPECT_NEAR(mesh.Bounds().sizes().x(), 0.002f, 1e-7f);
}

TEST(ObjMesh, RejectsBadFiles) {
  const fs::path dir = testing::CreateTestDir();
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadObjMesh(dir / "missing.obj"); },
                                    {"missing.obj", "does not exist"}));
  WriteTextFile(dir / "nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadObjMesh(dir / "nofaces.obj"); },
                                    {"nofaces.obj", "no faces"}));
  WriteTextFile(dir / "empty.obj", "");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadObjMesh(dir / "empty.obj"); },
                                    {"no faces"}));
  WriteTextFile(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadObjMesh(dir / "nan.obj"); },
                                    {"nan.obj", "vertex 2", "non-finite"}));
  WriteTextFile(dir / "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadObjMesh(dir / "inf.obj"); },
                                    {"non-finite"}));
  WriteTextFile(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadObjMesh(dir / "range.obj"); },
                                    {"range.obj"}));
  // 2^32 + 2 would wrap around to vertex 2 inside tinyobjloader.
  WriteTextFile(dir / "overflow.obj",
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 3 4294967298\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadObjMesh(dir / "overflow.obj"); },
      {"overflow.obj", "face index 4294967298", "line 4"}));
  WriteTextFile(dir / "overflow_uv.obj",
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/99999999999 3/1\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadObjMesh(dir / "overflow_uv.obj"); }, {"99999999999"}));
}

TEST(ObjMesh, ReadsMaterialsTexcoordsAndTextures) {
  const fs::path dir = testing::CreateTestDir();
  cv::Mat texture(4, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  WriteImage(dir / "tex.png", texture);
  WriteTextFile(dir / "m.mtl",
                "newmtl painted\nKd 0.5 0.25 1\nmap_Kd tex.png\n");
  WriteTextFile(
      dir / "quad.obj",
      "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl painted\nf 1/1 2/2 3/3 4/4\n");
  const Mesh without = ReadObjMesh(dir / "quad.obj");
  ASSERT_EQ(without.materials.size(), 1u);
  EXPECT_TRUE(without.materials[0].diffuse_texture.empty());
  EXPECT_EQ(without.materials[0].diffuse_texture_path, dir / "tex.png");
  ObjReadOptions options;
  options.load_textures = true;
  const Mesh mesh = ReadObjMesh(dir / "quad.obj", options);
  ASSERT_EQ(mesh.triangles.size(), 2u);
  ASSERT_EQ(mesh.triangle_texcoords.size(), 2u);
  EXPECT_EQ(mesh.triangle_materials[0], 0);
  EXPECT_FLOAT_EQ(mesh.materials[0].diffuse_color.y(), 0.25f);
  ASSERT_FALSE(mesh.materials[0].diffuse_texture.empty());
  EXPECT_EQ(mesh.materials[0].diffuse_texture.at<cv::Vec3b>(1, 1),
            cv::Vec3b(10, 20, 30));
  EXPECT_TRUE(mesh.texcoords[mesh.triangle_texcoords[0][1]].isApprox(
      Eigen::Vector2f(1, 0)));
}

TEST(ObjMesh, WriteReadRoundTrip) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.3f, 0.2f, 0.1f);
  const Mesh mesh = ReadObjMesh(dir / "box.obj");
  WriteObjMesh(mesh, dir / "copy.obj");
  const Mesh copy = ReadObjMesh(dir / "copy.obj");
  ASSERT_EQ(copy.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(copy.triangles, mesh.triangles);
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    EXPECT_TRUE(copy.vertices[i].isApprox(mesh.vertices[i]));
}

TEST(BinaryFile, WriterReaderRoundTripAndTruncation) {
  BinaryWriter writer;
  writer.Write<uint32_t>(0xCAFEu);
  writer.Write(std::string("kinetrack"));
  writer.WriteVector(std::vector<float>{1.5f, -2.0f});
  BinaryReader reader(writer.buffer(), "mem.bin");
  EXPECT_EQ(reader.Read<uint32_t>(), 0xCAFEu);
  EXPECT_EQ(reader.ReadString(), "kinetrack");
  EXPECT_EQ(reader.ReadVector<float>(), (std::vector<float>{1.5f, -2.0f}));
  EXPECT_TRUE(reader.AtEnd());
  EXPECT_THROW(reader.Read<uint8_t>(), Error);

  const std::string truncated =
      writer.buffer().substr(0, writer.buffer().size() - 3);
  BinaryReader short_reader(truncated, "short.bin");
  short_reader.Read<uint32_t>();
  short_reader.ReadString();
  EXPECT_TRUE(ThrowsErrorContaining([&] { short_reader.ReadVector<float>(); },
                                    {"short.bin", "truncated"}));
}

// Found by the model cache fuzzer: an M3T model file with a byte of 35
// where a bool belongs was copied into a bool (undefined behaviour).
TEST(BinaryFile, BooleansOtherThanZeroOrOneAreRefused) {
  const std::string bytes{'\x00', '\x01', '\x23'};
  BinaryReader reader(bytes, "flags.bin");
  EXPECT_FALSE(reader.Read<bool>());
  EXPECT_TRUE(reader.Read<bool>());
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { reader.Read<bool>(); },
      {"flags.bin", "boolean stored as 35", "byte 2", "expected 0 or 1"}));
}

TEST(BinaryFile, AtomicWriteReplacesWholeFileAndLeavesNoTemporary) {
  const fs::path dir = testing::CreateTestDir();
  WriteFileAtomically(dir / "a.bin", "first");
  WriteFileAtomically(dir / "a.bin", "second version");
  EXPECT_EQ(ReadFileToString(dir / "a.bin"), "second version");
  int n_files = 0;
  for (const auto &entry : fs::directory_iterator(dir)) {
    (void)entry;
    ++n_files;
  }
  EXPECT_EQ(n_files, 1);
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadFileToString(dir / "none.bin"); },
                                    {"none.bin", "does not exist"}));
}

TEST(Hasher, DistinguishesContent) {
  Hasher a, b, c;
  a.AddVector(std::vector<float>{1, 2, 3});
  b.AddVector(std::vector<float>{1, 2, 3});
  c.AddVector(std::vector<float>{1, 2, 3.0001f});
  EXPECT_EQ(a.digest(), b.digest());
  EXPECT_NE(a.digest(), c.digest());
}

TEST(ImageIo, ReadsWritesAndReportsErrors) {
  const fs::path dir = testing::CreateTestDir();
  cv::Mat depth(3, 5, CV_16UC1, cv::Scalar(1234));
  WriteImage(dir / "d.png", depth);
  const cv::Mat read = ReadImage(dir / "d.png");
  EXPECT_EQ(read.type(), CV_16UC1);
  EXPECT_EQ(read.at<uint16_t>(2, 4), 1234);
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadImage(dir / "x.png"); },
                                    {"x.png", "does not exist"}));
  WriteTextFile(dir / "corrupt.png", "not an image at all");
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadImage(dir / "corrupt.png"); },
                                    {"corrupt.png", "cannot be decoded"}));
  EXPECT_EQ(DescribeImageType(CV_8UC3), "8-bit unsigned, 3 channels");
}

// Found by fuzz/image_fuzzer: a 97-byte JPEG whose header declares 27285 x
// 22950 pixels took OpenCV 2 s and 670 MB to decode. A header declaring
// more than 2^27 pixels is refused before decoding.
TEST(ImageIo, AHeaderDeclaringAHugeImageIsRefusedBeforeDecoding) {
  const fs::path dir = testing::CreateTestDir();
  const cv::Mat small(8, 12, CV_8UC3, cv::Scalar(1, 2, 3));
  WriteImage(dir / "small.png", small);
  WriteImage(dir / "small.jpg", small);
  EXPECT_EQ(ReadImage(dir / "small.png").size(), small.size());
  EXPECT_EQ(ReadImage(dir / "small.jpg").size(), small.size());
  std::string png = ReadFileToString(dir / "small.png");
  for (int i : {16, 20}) png.replace(i, 4, std::string("\x00\x01\x00\x00", 4));
  WriteTextFile(dir / "huge.png", png);
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadImage(dir / "huge.png"); },
                                    {"huge.png", "65536 x 65536 image"}));
  std::string jpg = ReadFileToString(dir / "small.jpg");
  const size_t sof = jpg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  jpg.replace(sof + 5, 4, "\x59\xA6\x6A\x95");  // height, width
  WriteTextFile(dir / "huge.jpg", jpg);
  EXPECT_TRUE(ThrowsErrorContaining([&] { ReadImage(dir / "huge.jpg"); },
                                    {"huge.jpg", "27285 x 22950 image"}));
}

// cv::imdecode leaves an image it cannot decode untouched: a corrupt frame
// in the middle of a sequence was read as the previous frame (an
// evaluation scored it, `kinetrack track` tracked it).
TEST(ImageIo, ACorruptFrameAfterAGoodOneIsAnErrorNotTheGoodOneAgain) {
  const fs::path dir = testing::CreateTestDir();
  cv::Mat first(4, 6, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::Mat second(4, 6, CV_8UC3, cv::Scalar(40, 50, 60));
  WriteImage(dir / "0.png", first);
  WriteImage(dir / "1.png", second);
  // Exactly the marks' values at the first and last byte: decoded, not
  // mistaken for an untouched image.
  cv::Mat marked(4, 6, CV_8UC3, cv::Scalar(7, 7, 7));
  marked.data[0] = 0x5A;
  marked.data[marked.total() * marked.elemSize() - 1] = 0xA5;
  WriteImage(dir / "marked.png", marked);
  WriteTextFile(dir / "corrupt.png", "not an image at all");
  std::string png = ReadFileToString(dir / "1.png");
  WriteTextFile(dir / "truncated_header.png", png.substr(0, 20));
  cv::Mat image;
  std::vector<unsigned char> buffer;
  ReadImageInto(dir / "0.png", &image, &buffer);
  const unsigned char *memory = image.data;
  ReadImageInto(dir / "1.png", &image, &buffer);
  EXPECT_EQ(image.data, memory);  // reused
  EXPECT_EQ(image.at<cv::Vec3b>(3, 5), cv::Vec3b(40, 50, 60));
  ReadImageInto(dir / "marked.png", &image, &buffer);
  EXPECT_EQ(cv::norm(image, marked, cv::NORM_INF), 0.0);
  for (const char *bad : {"corrupt.png", "truncated_header.png"}) {
    ReadImageInto(dir / "1.png", &image, &buffer);
    EXPECT_TRUE(ThrowsErrorContaining(
        [&] { ReadImageInto(dir / bad, &image, &buffer); },
        {bad, "cannot be decoded"}))
        << bad;
  }
}

}  // namespace
}  // namespace kinetrack
