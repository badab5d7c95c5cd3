// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/eval/study.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace fs = std::filesystem;

namespace kinetrack {

void StudyOptions::Validate() const {
  if (dataset.empty()) throw Error("must name the dataset folder", {}, "dataset");
  if (frames == 0 || frames < -1)
    throw Error("must be >= 1 (or -1: all frames)", {}, "frames");
  if (threads < 0) throw Error("must be >= 0", {}, "threads");
  if (n_divides < 0) throw Error("must be >= 0", {}, "n_divides");
}

namespace {

// The options metafile each class of the grid goes to.
fs::path *OptionsFileOf(const std::string &group, EvaluationSettings *s) {
  if (group == "RegionModality") return &s->region_options;
  if (group == "DepthModality") return &s->depth_options;
  if (group == "TextureModality") return &s->texture_options;
  if (group == "Optimizer") return &s->optimizer_options;
  if (group == "Tracker") return &s->tracker_options;
  return nullptr;
}

// A grid value written back as YAML text.
std::string ValueText(const cv::FileNode &node, const fs::path &file,
                      const std::string &key) {
  if (node.isInt()) return std::to_string(static_cast<int>(node));
  if (node.isReal()) {
    char text[64];
    std::snprintf(text, sizeof(text), "%.9g", static_cast<double>(node));
    std::string value = text;
    if (value.find_first_of(".eEn") == std::string::npos) value += ".";
    return value;
  }
  if (node.isString()) {
    std::string escaped;
    for (char c : static_cast<std::string>(node)) {
      if (c == '"' || c == '\\') escaped += '\\';
      escaped += c;
    }
    return "\"" + escaped + "\"";
  }
  if (node.isSeq()) {
    std::string text = "[";
    for (size_t i = 0; i < node.size(); ++i)
      text += (i ? ", " : " ") + ValueText(node[static_cast<int>(i)], file, key);
    return text + " ]";
  }
  throw Error("values must be numbers, strings or sequences of them", file,
              key);
}

std::string PlainValue(const std::string &text) {
  if (text.size() >= 2 && text.front() == '"' && text.back() == '"')
    return text.substr(1, text.size() - 2);
  return text;
}

}  // namespace

StudyPlan PlanStudy(const fs::path &grid_path, const fs::path &out) {
  StudyPlan plan;
  plan.grid_path = grid_path;
  MetafileReader reader(grid_path);
  plan.options.Visit(reader);
  reader.Finish();
  try {
    plan.options.Validate();
  } catch (const Error &error) {
    throw error.WithFile(grid_path);
  }
  if (!reader.Has("grid"))
    throw Error("required key is missing (expected a mapping of classes to "
                "keys and their values, e.g. RegionModality: {n_lines_max: "
                "[100, 200]})",
                grid_path, "grid");
  const MetafileReader grid = reader.Child("grid");
  EvaluationSettings probe;
  for (const std::string &group : grid.Keys()) {
    if (!OptionsFileOf(group, &probe))
      throw Error("unknown class '" + group +
                      "' (a grid sweeps keys of RegionModality, "
                      "DepthModality, TextureModality, Optimizer or Tracker)",
                  grid_path, "grid." + group);
    const MetafileReader keys = grid.Child(group);
    for (const std::string &key : keys.Keys()) {
      StudyParameter parameter{group, key, {}};
      const cv::FileNode node = keys.node()[key];
      const std::string qualified = "grid." + group + "." + key;
      // A sequence lists the values to try; a scalar is the one value.
      if (node.isSeq()) {
        for (size_t i = 0; i < node.size(); ++i)
          parameter.values.push_back(
              ValueText(node[static_cast<int>(i)], grid_path, qualified));
      } else {
        parameter.values.push_back(ValueText(node, grid_path, qualified));
      }
      if (parameter.values.empty())
        throw Error("lists no values", grid_path, qualified);
      plan.parameters.push_back(std::move(parameter));
    }
  }
  if (plan.parameters.empty())
    throw Error("sweeps no key", grid_path, "grid");
  size_t n_settings = 1;
  for (const StudyParameter &p : plan.parameters) n_settings *= p.values.size();
  if (n_settings > 10000)
    throw Error("has " + std::to_string(n_settings) +
                    " combinations; a study is limited to 10000",
                grid_path, "grid");

  const fs::path dataset = plan.options.dataset;  // resolved by the reader
  EvaluationSettings base;
  base.preset = plan.options.preset;
  base.modalities = plan.options.modalities;
  base.model_occlusions = plan.options.model_occlusions;
  base.no_measure_occlusions = !plan.options.measure_occlusions;
  base.no_region_checking = !plan.options.region_checking;
  base.silhouette_checking = plan.options.silhouette_checking;
  base.no_reset = !plan.options.reset_on_failure;
  base.frames = plan.options.frames;
  base.n_divides = plan.options.n_divides;
  base.threads = plan.options.threads;
  base.models = plan.options.models;
  for (size_t s = 0; s < n_settings; ++s) {
    std::vector<int> combination(plan.parameters.size());
    size_t rest = s;
    for (size_t p = plan.parameters.size(); p-- > 0;) {
      combination[p] = static_cast<int>(rest % plan.parameters[p].values.size());
      rest /= plan.parameters[p].values.size();
    }
    EvaluationSettings settings = base;
    std::map<std::string, std::string> files;  // group -> metafile text
    for (size_t p = 0; p < plan.parameters.size(); ++p) {
      const StudyParameter &parameter = plan.parameters[p];
      std::string &text = files[parameter.group];
      if (text.empty()) text = "%YAML:1.2\n";
      text += parameter.key + ": " + parameter.values[combination[p]] + "\n";
    }
    const fs::path folder =
        out / "settings" / ("setting_" + std::to_string(s));
    fs::create_directories(folder);
    for (const auto &[group, text] : files) {
      const fs::path file = folder / (group + ".yaml");
      WriteFileAtomically(file, text);
      *OptionsFileOf(group, &settings) = file;
    }
    // Checked now, so that a bad value fails before hours of evaluation.
    try {
      MakeEvaluationOptions(settings, dataset);
    } catch (const Error &error) {
      throw error.WithContext("setting " + std::to_string(s) + " of " +
                              grid_path.string());
    }
    plan.combinations.push_back(std::move(combination));
    plan.settings.push_back(std::move(settings));
  }
  return plan;
}

namespace {
struct StudyRow {
  std::vector<std::string> values;
  size_t frames = 0;
  double success = 0.0, mean_ms = 0.0, median_ms = 0.0;
};

std::vector<StudyRow> Rows(const StudyPlan &plan,
                           const std::vector<EvaluationResult> &results) {
  KINETRACK_CHECK(results.size() == plan.settings.size(),
                  "one result per setting");
  std::vector<StudyRow> rows;
  for (size_t s = 0; s < results.size(); ++s) {
    StudyRow row;
    for (size_t p = 0; p < plan.parameters.size(); ++p)
      row.values.push_back(
          PlainValue(plan.parameters[p].values[plan.combinations[s][p]]));
    for (const SequenceResult &sequence : results[s].sequences)
      row.frames += sequence.frames.size();
    row.success = results[s].SuccessRate();
    row.mean_ms = results[s].MeanMilliseconds();
    row.median_ms = results[s].MedianMilliseconds();
    rows.push_back(std::move(row));
  }
  return rows;
}
}  // namespace

std::string FormatStudyTable(const StudyPlan &plan,
                             const std::vector<EvaluationResult> &results) {
  const std::vector<StudyRow> rows = Rows(plan, results);
  std::ostringstream out;
  out << "| setting |";
  for (const StudyParameter &p : plan.parameters) out << " " << p.name() << " |";
  out << " frames | success | mean ms | median ms |\n|---|";
  for (size_t p = 0; p < plan.parameters.size(); ++p) out << "---|";
  out << "---|---|---|---|\n";
  char cell[96];
  for (size_t s = 0; s < rows.size(); ++s) {
    out << "| " << s << " |";
    for (const std::string &v : rows[s].values) out << " " << v << " |";
    std::snprintf(cell, sizeof(cell), " %zu | %.1f%% | %.3f | %.3f |\n",
                  rows[s].frames, 100.0 * rows[s].success, rows[s].mean_ms,
                  rows[s].median_ms);
    out << cell;
  }
  return out.str();
}

void WriteStudyReport(const StudyPlan &plan,
                      const std::vector<EvaluationResult> &results,
                      const fs::path &out) {
  const std::vector<StudyRow> rows = Rows(plan, results);
  fs::create_directories(out);
  std::string csv = "setting";
  for (const StudyParameter &p : plan.parameters) csv += "," + p.name();
  csv += ",frames,success_rate,mean_ms,median_ms\n";
  char cell[96];
  for (size_t s = 0; s < rows.size(); ++s) {
    csv += std::to_string(s);
    for (const std::string &v : rows[s].values) {
      const bool quote = v.find_first_of(",\"") != std::string::npos;
      std::string escaped;
      for (char c : v) escaped += c == '"' ? std::string("\"\"") : std::string(1, c);
      csv += "," + (quote ? "\"" + escaped + "\"" : v);
    }
    std::snprintf(cell, sizeof(cell), ",%zu,%.6f,%.4f,%.4f\n", rows[s].frames,
                  rows[s].success, rows[s].mean_ms, rows[s].median_ms);
    csv += cell;
  }
  WriteFileAtomically(out / "study.csv", csv);
  WriteFileAtomically(out / "study.md",
                      "# Study " + plan.grid_path.filename().string() +
                          "\n\n" + FormatStudyTable(plan, results));

  // Success against mean time per frame, one labelled point per setting.
  const int width = 900, height = 600, margin = 70;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double min_ms = 1e30, max_ms = 0, min_success = 1.0, max_success = 0.0;
  for (const StudyRow &row : rows) {
    min_ms = std::min(min_ms, row.mean_ms);
    max_ms = std::max(max_ms, row.mean_ms);
    min_success = std::min(min_success, row.success);
    max_success = std::max(max_success, row.success);
  }
  const double ms_span = std::max(1e-3, max_ms - min_ms);
  const double success_span = std::max(1e-3, max_success - min_success);
  const cv::Rect area(margin, margin / 2, width - 3 * margin / 2,
                      height - 3 * margin / 2);
  cv::rectangle(image, area, cv::Scalar(180, 180, 180));
  for (size_t s = 0; s < rows.size(); ++s) {
    const cv::Point p(
        area.x + static_cast<int>(0.05 * area.width +
                                  0.9 * area.width *
                                      (rows[s].mean_ms - min_ms) / ms_span),
        area.y + area.height -
            static_cast<int>(0.05 * area.height +
                             0.9 * area.height *
                                 (rows[s].success - min_success) /
                                 success_span));
    cv::circle(image, p, 4, cv::Scalar(160, 80, 0), -1, cv::LINE_AA);
    cv::putText(image, std::to_string(s), p + cv::Point(6, -6),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  std::snprintf(cell, sizeof(cell),
                "success %.1f%% .. %.1f%% (up) against mean ms %.3f .. %.3f "
                "(right)",
                100.0 * min_success, 100.0 * max_success, min_ms, max_ms);
  cv::putText(image, cell, {margin, height - margin / 3},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  WriteImage(out / "study.png", image);
}

}  // namespace kinetrack
