// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/json_file.h>
#include <kinetrack/io/metafile.h>

#include <cmath>
#include <opencv2/core.hpp>

namespace fs = std::filesystem;

namespace kinetrack {

namespace {
constexpr int kMaxJsonNesting = 64;

// NUL bytes (OpenCV stops reading at the first) and nesting outside
// strings.
void CheckJsonText(const std::string &text, const fs::path &path) {
  int depth = 0, line = 1;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\0')
      throw Error("contains a NUL byte (line " + std::to_string(line) +
                      "); expected JSON text",
                  path);
    if (c == '\n') ++line;
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonNesting)
        throw Error("nests deeper than " + std::to_string(kMaxJsonNesting) +
                        " levels (line " + std::to_string(line) + ")",
                    path);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

}  // namespace

JsonFile::JsonFile(const fs::path &path) : path_(path) {
  const std::string text = ReadFileToString(path);
  CheckJsonText(text, path);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw Error("the file is empty; expected JSON", path);
  storage_ = std::make_shared<cv::FileStorage>();
  try {
    storage_->open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY |
                             cv::FileStorage::FORMAT_JSON);
  } catch (const cv::Exception &exception) {
    throw Error("could not parse the file as JSON: " + exception.err, path);
  } catch (const std::exception &exception) {
    throw Error(
        std::string("could not parse the file as JSON: ") + exception.what(),
        path);
  }
  if (!storage_->isOpened())
    throw Error("could not parse the file as JSON", path);
}

std::vector<std::string> JsonFile::Keys(const cv::FileNode &node,
                                        const std::string &where) const {
  if (!node.isMap())
    throw Error("expected a mapping, found " + DescribeFileNode(node), path_,
                where);
  std::vector<std::string> keys;
  for (auto it = node.begin(); it != node.end(); ++it)
    keys.push_back((*it).name());
  return keys;
}

std::vector<double> JsonFile::Numbers(const cv::FileNode &node, size_t n,
                                      const std::string &key) const {
  if (!node.isSeq() || node.size() != n)
    throw Error("expected " + std::to_string(n) + " numbers, found " +
                    DescribeFileNode(node),
                path_, key);
  std::vector<double> values;
  for (size_t i = 0; i < n; ++i) {
    const cv::FileNode item = node[static_cast<int>(i)];
    if (!item.isReal() && !item.isInt())
      throw Error("expected a number at index " + std::to_string(i) +
                      ", found " + DescribeFileNode(item),
                  path_, key);
    const double value = item.real();
    if (!std::isfinite(value))
      throw Error("non-finite number at index " + std::to_string(i), path_,
                  key);
    values.push_back(value);
  }
  return values;
}

double JsonFile::Number(const cv::FileNode &node,
                        const std::string &key) const {
  if (!node.isReal() && !node.isInt())
    throw Error("expected a number, found " + DescribeFileNode(node), path_,
                key);
  const double value = node.real();
  if (!std::isfinite(value)) throw Error("non-finite number", path_, key);
  return value;
}

int JsonFile::Integer(const cv::FileNode &node, const std::string &key) const {
  if (!node.isInt())
    throw Error("expected an integer, found " + DescribeFileNode(node), path_,
                key);
  return static_cast<int>(node);
}

}  // namespace kinetrack
