// SPDX-License-Identifier: MIT
// PCD files as the Choi dataset ships its frames: organized clouds read
// into a colour and a depth image, in each DATA form (written here and
// hand-made), and bad files as one clear error naming the file.
#include <gtest/gtest.h>
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/pcd_file.h>

#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>

#include "../support/test_support.h"

namespace fs = std::filesystem;

namespace kinetrack {
namespace {

OrganizedCloudImages RandomImages(int width, int height) {
  OrganizedCloudImages images;
  images.color = cv::Mat(height, width, CV_8UC3);
  cv::randu(images.color, cv::Scalar::all(0), cv::Scalar::all(256));
  images.depth = cv::Mat(height, width, CV_32FC1);
  cv::randu(images.depth, cv::Scalar(0.4), cv::Scalar(2.0));
  for (int v = 0; v < height; v += 3)
    images.depth.at<float>(v, v % width) = 0.0f;
  return images;
}

TEST(PcdFile, EveryDataFormReadsBackTheImagesWritten) {
  const fs::path dir = testing::CreateTestDir();
  const OrganizedCloudImages written = RandomImages(37, 23);
  for (const char *data : {"binary", "binary_compressed", "ascii"}) {
    const fs::path path = dir / (std::string(data) + ".pcd");
    WriteOrganizedPcd(path, written, 525.0f, 525.0f, 18.0f, 11.0f, data);
    const OrganizedCloudImages read = ReadOrganizedPcd(path);
    ASSERT_EQ(read.color.size(), written.color.size()) << data;
    EXPECT_EQ(cv::norm(read.color, written.color, cv::NORM_INF), 0.0) << data;
    // Missing points (NaN in the file) read as 0; ascii keeps 6 decimals.
    EXPECT_LT(cv::norm(read.depth, written.depth, cv::NORM_INF),
              std::strcmp(data, "ascii") ? 1e-7 : 1e-6)
        << data;
    EXPECT_EQ(read.depth.at<float>(3, 3), 0.0f) << data;
  }
}

TEST(PcdFile, HandMadeFilesWithOtherFieldsAndBackReferences) {
  const fs::path dir = testing::CreateTestDir();
  // PCL's usual ascii form: x y z and rgb as a float, a field to skip.
  WriteFileAtomically(dir / "ascii.pcd",
                      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb normal_x\n"
                      "SIZE 4 4 4 4 4\nTYPE F F F U F\nCOUNT 1 1 1 1 1\n"
                      "WIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\n"
                      "DATA ascii\n"
                      "0 0 1.5 16711680 0\nnan nan nan 65280 0\n"
                      "0 0 0.75 255 0\n0 0 2.25 16777215 0.5\n");
  const OrganizedCloudImages a = ReadOrganizedPcd(dir / "ascii.pcd");
  EXPECT_FLOAT_EQ(a.depth.at<float>(0, 0), 1.5f);
  EXPECT_EQ(a.depth.at<float>(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(a.depth.at<float>(1, 1), 2.25f);
  EXPECT_EQ(a.color.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));  // red
  EXPECT_EQ(a.color.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(a.color.at<cv::Vec3b>(1, 0), cv::Vec3b(255, 0, 0));  // blue
  // binary_compressed with a back reference: the z field of 4 points
  // (1.0f each: 00 00 80 3f) is 4 literal bytes and a copy of 12 from 4
  // back; the z field alone (FIELDS z), so the data is that one field.
  std::string lzf;
  lzf += static_cast<char>(3);  // 4 literals
  const float one = 1.0f;
  lzf.append(reinterpret_cast<const char *>(&one), 4);
  // Copy of 12 bytes: length field 12 - 2 = 10 >= 7: 7 + next byte 3.
  lzf += static_cast<char>((7 << 5) | 0);
  lzf += static_cast<char>(3);
  lzf += static_cast<char>(3);  // 4 bytes back: offset 3 + 1
  const uint32_t sizes[2] = {static_cast<uint32_t>(lzf.size()), 16};
  const std::string header =
      "VERSION 0.7\nFIELDS z\nSIZE 4\nTYPE F\nCOUNT 1\nWIDTH 2\nHEIGHT 2\n"
      "POINTS 4\nDATA binary_compressed\n";
  WriteFileAtomically(
      dir / "lzf.pcd",
      header + std::string(reinterpret_cast<const char *>(sizes), 8) + lzf);
  const OrganizedCloudImages c = ReadOrganizedPcd(dir / "lzf.pcd");
  for (int i = 0; i < 4; ++i) EXPECT_EQ(c.depth.at<float>(i / 2, i % 2), 1.0f);
  // A reference before the start is corrupt data, not a read out of bounds.
  std::string bad = lzf;
  bad[7] = static_cast<char>(100);  // 101 bytes back of 4 written
  WriteFileAtomically(
      dir / "bad_lzf.pcd",
      header + std::string(reinterpret_cast<const char *>(sizes), 8) + bad);
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { ReadOrganizedPcd(dir / "bad_lzf.pcd"); },
      {"bad_lzf.pcd", "corrupt"}));
}

TEST(PcdFile, BadFilesAreOneClearError) {
  const fs::path dir = testing::CreateTestDir();
  const fs::path path = dir / "cloud.pcd";
  WriteOrganizedPcd(path, RandomImages(8, 6), 500.0f, 500.0f, 4.0f, 3.0f);
  const std::string good = ReadFileToString(path);
  WriteFileAtomically(path, good.substr(0, good.size() - 10));
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { ReadOrganizedPcd(path); }, {"cloud.pcd", "fewer than the 768"}));
  WriteFileAtomically(path, "# .PCD v0.7\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"cloud.pcd", "not a PCD file"}));
  const std::string h = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  WriteFileAtomically(path, h + "WIDTH 48\nHEIGHT 1\nPOINTS 48\nDATA binary\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"unorganized"}));
  WriteFileAtomically(path,
                      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F X\nCOUNT 1 1 1\n"
                      "WIDTH 4\nHEIGHT 2\nDATA binary\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"field 'z'", "unknown type"}));
  WriteFileAtomically(path, h + "WIDTH 4\nHEIGHT 2\nPOINTS 9\nDATA binary\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"POINTS 9"}));
  WriteFileAtomically(path,
                      "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\n"
                      "WIDTH 4\nHEIGHT 2\nDATA ascii\n1 2\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"no z field"}));
  WriteFileAtomically(path, h + "WIDTH 2\nHEIGHT 2\nDATA ascii\n1 2 3\n4 5\n" +
                                std::string(20, ' '));
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"ascii data ends at point 1"}));
  WriteFileAtomically(path, h + "WIDTH 2\nHEIGHT 2\nDATA ascii\n1 2 3\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"too few for 4 points"}));
  // A header promising 2^26 points with no data allocates nothing.
  WriteFileAtomically(path,
                      h + "WIDTH 8192\nHEIGHT 8192\nDATA binary_compressed\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"too short for WIDTH x HEIGHT"}));
  WriteFileAtomically(path, h + "WIDTH 2\nHEIGHT 2\nDATA lzma\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ReadOrganizedPcd(path); },
                                             {"DATA 'lzma'"}));
}

}  // namespace
}  // namespace kinetrack
