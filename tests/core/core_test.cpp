// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/intrinsics.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/text.h>

#include <vector>

namespace kinetrack {
namespace {

TEST(Error, FormatsFileKeyAndReason) {
  const Error error("expected a number", "/tmp/body.yaml",
                    "geometry_unit_in_meter");
  EXPECT_STREQ(
      error.what(),
      "/tmp/body.yaml: key 'geometry_unit_in_meter': expected a number");
  EXPECT_EQ(error.reason(), "expected a number");
  EXPECT_EQ(error.key(), "geometry_unit_in_meter");
  const Error without_file("bad", {}, "k");
  EXPECT_EQ(std::string(without_file.WithFile("a.yaml").what()),
            "a.yaml: key 'k': bad");
  EXPECT_EQ(std::string(error.WithFile("other.yaml").what()),
            std::string(error.what()));
}

TEST(Logging, SinkReceivesMessagesAtOrAboveLevel) {
  std::vector<std::pair<LogLevel, std::string>> messages;
  SetLogSink([&](LogLevel level, const std::string &message) {
    messages.emplace_back(level, message);
  });
  const LogLevel previous = GetLogLevel();
  SetLogLevel(LogLevel::kWarning);
  KINETRACK_LOG(kInfo) << "dropped";
  KINETRACK_LOG(kWarning) << "kept " << 42;
  KINETRACK_LOG(kError) << "also kept";
  SetLogLevel(LogLevel::kOff);
  KINETRACK_LOG(kError) << "silenced";
  SetLogLevel(previous);
  ResetLogSink();
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_EQ(messages[0].first, LogLevel::kWarning);
  EXPECT_EQ(messages[0].second, "kept 42");
  EXPECT_EQ(messages[1].second, "also kept");
}

TEST(Logging, ParsesLevelNames) {
  LogLevel level = LogLevel::kInfo;
  EXPECT_TRUE(ParseLogLevel("DEBUG", &level));
  EXPECT_EQ(level, LogLevel::kDebug);
  EXPECT_TRUE(ParseLogLevel("warning", &level));
  EXPECT_EQ(level, LogLevel::kWarning);
  EXPECT_FALSE(ParseLogLevel("loud", &level));
  EXPECT_EQ(level, LogLevel::kWarning);
}

TEST(Text, EditDistanceAndSuggestions) {
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3);
  EXPECT_EQ(EditDistance("", "abc"), 3);
  EXPECT_EQ(EditDistance("same", "same"), 0);
  const std::vector<std::string> keys = {
      "geometry_path", "geometry_unit_in_meter", "region_id", "body_id"};
  EXPECT_EQ(NearestWord("geometry_unit_in_meters", keys),
            "geometry_unit_in_meter");
  EXPECT_EQ(NearestWord("regoin_id", keys), "region_id");
  EXPECT_EQ(NearestWord("completely_unrelated", keys), "");
  EXPECT_EQ(DidYouMean("body_di", keys), " (did you mean 'body_id'?)");
}

TEST(Intrinsics, ValidateRejectsDegenerateValues) {
  Intrinsics intrinsics{650.0f, 647.0f, 324.0f, 257.0f, 640, 512};
  EXPECT_NO_THROW(intrinsics.Validate());
  Intrinsics zero_focal = intrinsics;
  zero_focal.f_u = 0.0f;
  EXPECT_THROW(zero_focal.Validate(), Error);
  Intrinsics no_width = intrinsics;
  no_width.width = 0;
  EXPECT_THROW(no_width.Validate(), Error);
  Intrinsics nan_pp = intrinsics;
  nan_pp.pp_x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(nan_pp.Validate(), Error);
}

TEST(Intrinsics, ProjectAndUnprojectAreInverse) {
  const Intrinsics intrinsics{650.0f, 647.0f, 324.3f, 257.3f, 640, 512};
  const Eigen::Vector3f point(0.05f, -0.02f, 0.6f);
  const Eigen::Vector2f pixel = intrinsics.Project(point);
  EXPECT_NEAR(pixel.x(), 0.05f * 650.0f / 0.6f + 324.3f, 1e-3f);
  EXPECT_LT((intrinsics.Unproject(pixel.x(), pixel.y(), 0.6f) - point).norm(),
            1e-6f);
}

}  // namespace
}  // namespace kinetrack
