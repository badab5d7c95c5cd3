// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/metafile.h>
#include <sys/stat.h>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::PoseYaml;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

// Exercises every value type the reader supports.
struct AllTypes {
  bool flag = false;
  int count = 3;
  float ratio = 0.5f;
  double precise = 0.25;
  std::string label = "none";
  fs::path model_path;
  fs::path data_path;
  std::vector<float> scales = {6, 4, 2, 1};
  std::vector<int> ids;
  std::vector<bool> directions = {true, true, true, true, true, true};
  std::vector<std::string> names;
  Transform3fA pose = Transform3fA::Identity();
  Eigen::MatrixXf matrix;
  Intrinsics intrinsics;
  std::vector<Eigen::Vector3f> points;

  void Validate() const {
    if (count < 0) throw Error("must be >= 0", {}, "count");
  }
  template <typename V>
  void Visit(V &v) {
    v.Optional("flag", &flag);
    v.Required("count", &count);
    v.Optional("ratio", &ratio);
    v.Optional("precise", &precise);
    v.Optional("label", &label);
    v.InferablePath("model_path", &model_path, ".bin", false);
    v.Optional("data_path", &data_path);
    v.Optional("scales", &scales);
    v.Optional("ids", &ids);
    v.Optional("directions", &directions);
    v.Optional("names", &names);
    v.Optional("pose", &pose);
    v.Optional("matrix", &matrix);
    v.Optional("intrinsics", &intrinsics);
    v.Optional("points", &points);
  }
};

Transform3fA SamplePose() {
  Transform3fA pose = Transform3fA::Identity();
  pose.rotate(Eigen::AngleAxisf(0.4f, Eigen::Vector3f(1, 2, -1).normalized()));
  pose.translation() << 0.1f, -0.2f, 0.75f;
  return pose;
}

std::string FullYaml() {
  return "%YAML:1.2\n"
         "flag: 1\n"
         "count: 7\n"
         "ratio: 0.125\n"
         "precise: 2\n"
         "label: \"hello\"\n"
         "model_path: INFER_FROM_NAME\n"
         "data_path: \"sub/data.txt\"\n"
         "scales: [5, 2.5, 1]\n"
         "ids: [1, 2, 3]\n"
         "directions: [0, 0, 1, 0, 0, 0]\n"
         "names: [a, b]\n"
         "pose: " +
         PoseYaml(SamplePose()) +
         "matrix: !!opencv-matrix\n  rows: 2\n  cols: 3\n  dt: f\n  data: [1, "
         "2, 3, 4, 5, 6]\n"
         "intrinsics: {f_u: 650.048, f_v: 647.183, pp_x: 324.328, pp_y: "
         "257.323, width: 640, height: 512}\n"
         "points: [[0.1, 0.2, 0.3], [-1, 0, 1]]\n";
}

// Found by fuzz/metafile_fuzzer: OpenCV's parser loops forever on a key
// indented less than the first one; an error naming both lines instead.
TEST(MetafileFuzzFindings, KeysLeftOfTheFirstKeyAreAnErrorNotAHang) {
  const std::filesystem::path dir = testing::CreateTestDir();
  testing::WriteTextFile(dir / "shifted.yaml", "%YAML:1.2\n  a: 1\nb:\n- 1\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { MetafileReader reader(dir / "shifted.yaml"); },
      {"shifted.yaml", "line 3 is indented less than the first key (line 2"}));
  testing::WriteTextFile(dir / "percent.yaml", " s: 4\n% d-\n ");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { MetafileReader reader(dir / "percent.yaml"); },
      {"percent.yaml", "line 2 is indented less than the first key"}));
  // A consistently indented file and comments or directives in column 0
  // stay valid.
  testing::WriteTextFile(dir / "indented.yaml",
                         "%YAML:1.2\n# comment\n  a: 1\n  b: [1,\n    2]\n");
  MetafileReader reader(dir / "indented.yaml");
  EXPECT_TRUE(reader.Has("b"));
}

// Found by fuzz/metafile_fuzzer (2026-12-20, reduced): content on the
// line of a document marker ("--- L:2") and a line "--@-" make OpenCV's
// parser loop forever; such a line is an error naming it. A marker on a
// line of its own (as kinetrack and M3T write files) stays valid.
TEST(MetafileFuzzFindings, ContentOnADocumentMarkerLineIsAnErrorNotAHang) {
  const std::filesystem::path dir = testing::CreateTestDir();
  for (const char *text :
       {"--- L:2\n--@-\nx", "---L:2\n--@-\nx", "%YAML:1.2\n--- {a: 1}\n--@-\nx",
        "a: 1\n...b\n", "a:\n  x: 1\n...#c\n  - name: l"}) {
    testing::WriteTextFile(dir / "marker.yaml", text);
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { MetafileReader reader(dir / "marker.yaml"); },
        {"marker.yaml", "after the document marker"}))
        << text;
  }
  testing::WriteTextFile(dir / "plain.yaml",
                         "%YAML:1.2\n---   # a comment\na: 1\n...\n");
  MetafileReader reader(dir / "plain.yaml");
  EXPECT_TRUE(reader.Has("a"));
}

// Found by fuzz/pose_file_fuzzer through a calibration file (2026-12-21):
// "---\n...\n-\n" (content after the document end) made OpenCV's parser
// loop forever; and a second "---" document was dropped unread. A metafile
// is one document: both are errors naming the line.
TEST(MetafileFuzzFindings, OneDocumentPerMetafile) {
  const std::filesystem::path dir = testing::CreateTestDir();
  for (const char *text :
       {"---\n...\n-\n", "---\n...\n-\n\xcb", "a: 1\n...\nb: 2\n",
        "%YAML:1.2\n---\na: 1\n...\n# c\n-"}) {
    testing::WriteTextFile(dir / "after_end.yaml", text);
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { MetafileReader reader(dir / "after_end.yaml"); },
        {"after_end.yaml", "follows the end of the document",
         "one YAML document"}))
        << text;
  }
  testing::WriteTextFile(dir / "two.yaml", "%YAML:1.2\n---\na: 1\n---\nb: 2\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { MetafileReader reader(dir / "two.yaml"); },
      {"two.yaml", "line 4 starts a second YAML document", "line 3"}));
  // Comments and blank lines after the end, a marker before any content.
  testing::WriteTextFile(dir / "one.yaml",
                         "%YAML:1.2\n# header\n---\na: 1\n...\n\n# done\n");
  MetafileReader reader(dir / "one.yaml");
  EXPECT_TRUE(reader.Has("a"));
}

// Found by fuzz/metafile_fuzzer in a mangled copy of an example
// configuration (reduced): an entry whose key is empty makes OpenCV's YAML
// parser throw std::length_error; one clear error naming the file.
TEST(MetafileFuzzFindings, ParserFailuresAreOneClearError) {
  const std::filesystem::path dir = testing::CreateTestDir();
  testing::WriteTextFile(dir / "mangled.yaml", "a:\n  - e:a\n    :");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { MetafileReader reader(dir / "mangled.yaml"); },
      {"mangled.yaml", "could not parse file as YAML"}));
}

TEST(MetafileReader, ReadsEveryTypeAndResolvesPaths) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "conf" / "thing.yaml", FullYaml());
  const AllTypes options =
      ReadOptionsFromMetafile<AllTypes>(dir / "conf" / "thing.yaml", "thing");
  EXPECT_TRUE(options.flag);
  EXPECT_EQ(options.count, 7);
  EXPECT_FLOAT_EQ(options.ratio, 0.125f);
  EXPECT_DOUBLE_EQ(options.precise, 2.0);
  EXPECT_EQ(options.label, "hello");
  EXPECT_EQ(options.model_path, dir / "conf" / "thing.bin");
  EXPECT_EQ(options.data_path, dir / "conf" / "sub" / "data.txt");
  EXPECT_EQ(options.scales, (std::vector<float>{5, 2.5f, 1}));
  EXPECT_EQ(options.ids, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(options.directions,
            (std::vector<bool>{false, false, true, false, false, false}));
  EXPECT_EQ(options.names, (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(testing::PosesNear(SamplePose(), options.pose, 1e-6f, 1e-6f));
  ASSERT_EQ(options.matrix.rows(), 2);
  ASSERT_EQ(options.matrix.cols(), 3);
  EXPECT_FLOAT_EQ(options.matrix(1, 0), 4.0f);
  EXPECT_FLOAT_EQ(options.intrinsics.f_u, 650.048f);
  EXPECT_EQ(options.intrinsics.height, 512);
  ASSERT_EQ(options.points.size(), 2u);
  EXPECT_FLOAT_EQ(options.points[1].z(), 1.0f);
}

// Enum options (MetafileEnum): read from M3T's number or the name, written
// as M3T writes them (the number), listed with their values; any other value
// is one error naming the valid ones.
struct WithIdType {
  IDType id_type = IDType::kBody;
  void Validate() const {}
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("id_type", &id_type);
  }
};

TEST(MetafileReader, EnumsReadNumbersOrNamesAndNameTheValidValues) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "number.yaml", "%YAML:1.2\nid_type: 1\n");
  EXPECT_EQ(ReadOptionsFromMetafile<WithIdType>(dir / "number.yaml").id_type,
            IDType::kRegion);
  WriteTextFile(dir / "name.yaml", "%YAML:1.2\nid_type: region\n");
  EXPECT_EQ(ReadOptionsFromMetafile<WithIdType>(dir / "name.yaml").id_type,
            IDType::kRegion);
  WriteTextFile(dir / "bad.yaml", "%YAML:1.2\nid_type: 2\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadOptionsFromMetafile<WithIdType>(dir / "bad.yaml"); },
      {"bad.yaml", "id_type",
       "expected one of 0 (body), 1 (region), got '2'"}));
  WriteTextFile(dir / "typo.yaml", "%YAML:1.2\nid_type: regoin\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadOptionsFromMetafile<WithIdType>(dir / "typo.yaml"); },
      {"got 'regoin'"}));
  WithIdType region;
  region.id_type = IDType::kRegion;
  WriteOptionsToMetafile(region, dir / "written.yaml");
  EXPECT_NE(
      testing::ReadFileToStringForTest(dir / "written.yaml").find("id_type: 1"),
      std::string::npos);
  EXPECT_EQ(ReadOptionsFromMetafile<WithIdType>(dir / "written.yaml").id_type,
            IDType::kRegion);
  const auto keys = OptionKeys<WithIdType>();
  ASSERT_EQ(keys.size(), 1u);
  EXPECT_EQ(keys[0].type, "one of 0 (body), 1 (region)");
  EXPECT_EQ(keys[0].default_value, "0");
}

TEST(MetafileReader, KeepsDefaultsForAbsentKeysAndAcceptsPlainYaml) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "plain.yaml",
                "count: 2\nflag: true\nscales: 3\n");  // no %YAML line
  const AllTypes options =
      ReadOptionsFromMetafile<AllTypes>(dir / "plain.yaml");
  EXPECT_EQ(options.count, 2);
  EXPECT_TRUE(options.flag);
  EXPECT_EQ(options.scales,
            std::vector<float>{3});  // a scalar is a sequence of one
  EXPECT_EQ(options.label, "none");
  EXPECT_TRUE(options.model_path.empty());
}

TEST(MetafileReader, OverridesOnlyTheFilesKeysOfAGivenBase) {
  // The evaluator's --region-options and friends: a preset's values stay
  // where the file says nothing.
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "override.yaml", "count: 2\nratio: 0.75\n");
  AllTypes base;
  base.label = "preset";
  base.ratio = 0.1f;
  base.scales = {5, 2, 2, 1};
  const AllTypes options =
      ReadOptionsFromMetafile(dir / "override.yaml", {}, base);
  EXPECT_EQ(options.count, 2);
  EXPECT_EQ(options.ratio, 0.75f);
  EXPECT_EQ(options.label, "preset");
  EXPECT_EQ(options.scales, (std::vector<float>{5, 2, 2, 1}));
  // Validation runs on the result.
  WriteTextFile(dir / "bad.yaml", "count: -1\n");
  EXPECT_THROW(ReadOptionsFromMetafile(dir / "bad.yaml", {}, base), Error);
}

TEST(MetafileWriter, RoundTripsEveryType) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "in" / "thing.yaml", FullYaml());
  const AllTypes original =
      ReadOptionsFromMetafile<AllTypes>(dir / "in" / "thing.yaml", "thing");
  WriteOptionsToMetafile(original, dir / "out" / "written.yaml");
  // No temporary file is left behind.
  int n_files = 0;
  for (const auto &entry : fs::directory_iterator(dir / "out")) {
    (void)entry;
    ++n_files;
  }
  EXPECT_EQ(n_files, 1);
  const AllTypes copy =
      ReadOptionsFromMetafile<AllTypes>(dir / "out" / "written.yaml", "thing");
  EXPECT_EQ(copy.flag, original.flag);
  EXPECT_EQ(copy.count, original.count);
  EXPECT_EQ(copy.ratio, original.ratio);
  EXPECT_EQ(copy.precise, original.precise);
  EXPECT_EQ(copy.label, original.label);
  EXPECT_EQ(copy.model_path,
            original.model_path);  // absolute paths survive a move
  EXPECT_EQ(copy.data_path, original.data_path);
  EXPECT_EQ(copy.scales, original.scales);
  EXPECT_EQ(copy.ids, original.ids);
  EXPECT_EQ(copy.directions, original.directions);
  EXPECT_EQ(copy.names, original.names);
  EXPECT_TRUE(copy.pose.isApprox(original.pose, 1e-6f));
  EXPECT_TRUE(copy.matrix.isApprox(original.matrix));
  EXPECT_EQ(copy.intrinsics, original.intrinsics);
  ASSERT_EQ(copy.points.size(), original.points.size());
  EXPECT_TRUE(copy.points[0].isApprox(original.points[0]));
}

TEST(MetafileReader, RejectsMisspelledKeyWithSuggestion) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "m.yaml", "%YAML:1.2\ncount: 1\nscale: [1, 2]\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadOptionsFromMetafile<AllTypes>(dir / "m.yaml"); },
      {"m.yaml", "'scale'", "unknown key", "did you mean 'scales'"}));
  // A key close to no valid key has no effect: a warning (M3T ignores such
  // keys), or an error under the strict policy.
  WriteTextFile(dir / "n.yaml", "%YAML:1.2\ncount: 1\nzzzzzzzzzzzz: 1\n");
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, const std::string &message) {
    if (level == LogLevel::kWarning) warnings.push_back(message);
  });
  EXPECT_NO_THROW(ReadOptionsFromMetafile<AllTypes>(dir / "n.yaml"));
  ResetLogSink();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("'zzzzzzzzzzzz' has no effect"), std::string::npos)
      << warnings[0];
  {
    MetafileKeyAudit audit(UnknownKeyPolicy::kStrict);
    ReadOptionsFromMetafile<AllTypes>(dir / "n.yaml");
    const auto findings = audit.Findings();
    ASSERT_EQ(findings.size(), 1u);
    EXPECT_TRUE(findings[0].error);
    EXPECT_EQ(findings[0].key, "zzzzzzzzzzzz");
  }
}

// A second class reading the same file (M3T's shared metafiles).
struct OtherOptions {
  int other_class_key = 0;
  int n_lines_max = 0;
  template <typename V>
  void Visit(V &v) {
    v.Optional("other_class_key", &other_class_key);
    v.Optional("n_lines_max", &n_lines_max);
  }
  void Validate() const {}
};

TEST(MetafileKeyAudit, AKeyReadByAnyReaderOfTheFileHasAnEffect) {
  // M3T's configs name one file as the metafile of several entries, each
  // reading only its own keys: judged together, only keys no reader asked
  // for are reported, once each.
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "shared.yaml",
                "%YAML:1.2\ncount: 1\nother_class_key: 2\nn_lines: 200\n"
                "scalez: [1]\n");
  MetafileKeyAudit audit(UnknownKeyPolicy::kM3T);
  EXPECT_EQ(ReadOptionsFromMetafile<AllTypes>(dir / "shared.yaml").count, 1);
  EXPECT_EQ(ReadOptionsFromMetafile<OtherOptions>(dir / "shared.yaml")
                .other_class_key,
            2);
  ReadOptionsFromMetafile<OtherOptions>(dir / "shared.yaml");
  const auto findings = audit.Findings();
  ASSERT_EQ(findings.size(), 2u);
  // n_lines: an obsolete M3T key, ignored with a note naming its successor.
  EXPECT_EQ(findings[0].key, "n_lines");
  EXPECT_FALSE(findings[0].error);
  EXPECT_NE(findings[0].Reason().find("n_lines_max"), std::string::npos);
  // scalez: one edit from 'scales', a misspelling and so an error.
  EXPECT_EQ(findings[1].key, "scalez");
  EXPECT_TRUE(findings[1].error);
  EXPECT_NE(findings[1].Reason().find("did you mean 'scales'"),
            std::string::npos);
}

TEST(MetafileReader, RejectsWrongTypesNamingFileKeyAndExpectation) {
  const fs::path dir = testing::CreateTestDir();
  struct Case {
    std::string yaml;
    std::vector<std::string> fragments;
  };
  const std::vector<Case> cases = {
      {"count: 1.5\n", {"'count'", "expected an integer", "1.5"}},
      {"count: abc\n", {"'count'", "expected an integer", "the string 'abc'"}},
      {"count: 1\nratio: fast\n", {"'ratio'", "expected a number"}},
      {"count: 1\nflag: 2\n", {"'flag'", "expected 0 or 1"}},
      {"count: 1\nlabel: 4\n", {"'label'", "expected a string"}},
      {"count: 1\nscales: [1, x]\n", {"'scales'", "sequence of numbers"}},
      {"count: 1\nids: [1, 2.5]\n", {"'ids'", "sequence of integers"}},
      {"count: 1\npose: [1, 2, 3]\n", {"'pose'", "!!opencv-matrix"}},
      {"count: 1\npose: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  "
       "data: [1,0,0,0,1,0,0,0,1]\n",
       {"'pose'", "4x4", "3x3"}},
      {"count: 1\npose: !!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  "
       "data: [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n",
       {"'pose'", "not a rigid transformation"}},
      {"count: 1\npose: !!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  "
       "data: [1,0,0]\n",
       {"'pose'", "invalid !!opencv-matrix"}},
      // Found by fuzz/metafile_fuzzer: a mistyped size made OpenCV allocate
      // rows x cols (64 GB) before the data was compared with it.
      {"count: 1\npose: !!opencv-matrix\n  rows: 4\n  cols: 400000000\n  "
       "dt: d\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n",
       {"'pose'", "cols must be a whole number in 1..100000"}},
      {"count: 1\npose: !!opencv-matrix\n  rows: 4\n  cols: \xe1"
       "4\n  "
       "dt: d\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n",
       {"'pose'", "invalid !!opencv-matrix"}},
      {"count: 1\npose: !!opencv-matrix\n  rows: 4\n  cols: 5\n  dt: d\n  "
       "data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n",
       {"'pose'", "data holds 16 values, not rows x cols = 4x5"}},
      {"count: 1\nintrinsics: {f_u: 1, f_v: 1, pp_x: 1, pp_y: 1, width: 10}\n",
       {"'intrinsics.height'", "required key is missing"}},
      {"count: 1\nintrinsics: {f_u: 1, f_v: 1, pp_x: 1, pp_y: 1, width: 10, "
       "height: 10, f_uu: 3}\n",
       {"'intrinsics.f_uu'", "unknown key", "did you mean 'f_u'"}},
      {"count: 1\nintrinsics: {f_u: -1, f_v: 1, pp_x: 1, pp_y: 1, width: 10, "
       "height: 10}\n",
       {"'intrinsics'", "f_u and f_v must be > 0"}},
      {"count: 1\npoints: [[1, 2]]\n", {"'points'", "[x, y, z]"}},
      {"flag: 1\n", {"'count'", "required key is missing", "an integer"}},
      {"count: -4\n", {"'count'", "must be >= 0"}},
  };
  for (const Case &c : cases) {
    WriteTextFile(dir / "bad.yaml", "%YAML:1.2\n" + c.yaml);
    std::vector<std::string> fragments = c.fragments;
    fragments.push_back("bad.yaml");
    try {
      ReadOptionsFromMetafile<AllTypes>(dir / "bad.yaml");
      ADD_FAILURE() << "accepted: " << c.yaml;
    } catch (const Error &error) {
      for (const auto &fragment : fragments)
        EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos)
            << "'" << error.what() << "' lacks '" << fragment
            << "' for: " << c.yaml;
    }
  }
}

TEST(MetafileReader, ReportsMissingFilesAndSyntaxErrorsWithLine) {
  const fs::path dir = testing::CreateTestDir();
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { MetafileReader reader(dir / "nope.yaml"); },
                            {"nope.yaml", "does not exist"}));
  EXPECT_TRUE(ThrowsErrorContaining([&] { MetafileReader reader(dir); },
                                    {"expected a YAML metafile"}));
  fs::create_directories(dir / "folder.yaml");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { MetafileReader reader(dir / "folder.yaml"); }, {"directory"}));
  WriteTextFile(dir / "broken.yaml",
                "%YAML:1.2\ncount: 1\nscales: [1, 2\nratio: 3\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { MetafileReader reader(dir / "broken.yaml"); },
                            {"broken.yaml", "YAML syntax error at line"}));
  WriteTextFile(dir / "list.yaml", "%YAML:1.2\n- 1\n- 2\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { MetafileReader reader(dir / "list.yaml"); },
                            {"list.yaml", "mapping"}));
  WriteTextFile(dir / "infer.yaml", "count: 1\nmodel_path: INFER_FROM_NAME\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadOptionsFromMetafile<AllTypes>(dir / "infer.yaml"); },
      {"'model_path'", "INFER_FROM_NAME needs the name"}));
}

// Inputs OpenCV's parser mishandles: a NUL byte (it silently stops there),
// nesting deep enough to overflow its recursive parser (flow or block
// style), a FIFO (reading would block forever), a key given twice (the
// first wins unread, as in M3T: a warning, an error when strict).
TEST(MetafileReader, RefusesInputsTheParserMishandles) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "nul.yaml",
                std::string("%YAML:1.2\ncount: 1\n") + '\0' + "ratio: 2\n");
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { MetafileReader reader(dir / "nul.yaml"); },
                            {"nul.yaml", "NUL byte (line 3)"}));
  WriteTextFile(dir / "deep.yaml",
                "%YAML:1.2\ncount: " + std::string(50000, '[') +
                    std::string(50000, ']') + "\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { MetafileReader reader(dir / "deep.yaml"); },
      {"deep.yaml", "nests deeper than 200 levels (line 2)"}));
  std::string dashes = "%YAML:1.2\ncount:\n";
  for (int i = 0; i < 50000; ++i) dashes += "- ";
  dashes += "1\n";
  WriteTextFile(dir / "dashes.yaml", dashes);
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { MetafileReader reader(dir / "dashes.yaml"); },
      {"dashes.yaml", "nests deeper than 200 levels (line 3)"}));
  // Brackets inside quotes and comments are not nesting.
  WriteTextFile(dir / "quoted.yaml",
                "%YAML:1.2\nlabel: \"" + std::string(300, '[') + "\"\n# " +
                    std::string(300, '{') + "\ncount: 4\n");
  EXPECT_EQ(ReadOptionsFromMetafile<AllTypes>(dir / "quoted.yaml").count, 4);
  const fs::path fifo = dir / "fifo.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_TRUE(ThrowsErrorContaining([&] { MetafileReader reader(fifo); },
                                    {"fifo.yaml", "FIFO (named pipe)"}));

  WriteTextFile(dir / "twice.yaml",
                "%YAML:1.2\ncount: 1\nratio: 2\ncount: 7\n");
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, const std::string &message) {
    if (level == LogLevel::kWarning) warnings.push_back(message);
  });
  const AllTypes read = ReadOptionsFromMetafile<AllTypes>(dir / "twice.yaml");
  ResetLogSink();
  EXPECT_EQ(read.count, 1);  // the first, as M3T reads it
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("key 'count' is given twice"), std::string::npos)
      << warnings[0];
  MetafileKeyAudit strict(UnknownKeyPolicy::kStrict);
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ReadOptionsFromMetafile<AllTypes>(dir / "twice.yaml"); },
      {"twice.yaml", "key 'count' is given twice"}));
}

TEST(KeyLister, ListsDeclaredKeysInOrder) {
  const auto keys = OptionKeys<AllTypes>();
  ASSERT_EQ(keys.size(), 15u);
  EXPECT_EQ(keys[0].name, "flag");
  EXPECT_FALSE(keys[0].required);
  EXPECT_EQ(keys[1].name, "count");
  EXPECT_TRUE(keys[1].required);
}

}  // namespace
}  // namespace kinetrack
