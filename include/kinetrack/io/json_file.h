// SPDX-License-Identifier: MIT
// Reading JSON files (BOP's scene and model files) through OpenCV's
// FileStorage parser, guarded as metafiles are: regular files only, no NUL
// bytes, nesting limited (OpenCV's recursive parser overflows the stack on
// deep nesting), and every error naming the file and the key.
#ifndef KINETRACK_IO_JSON_FILE_H_
#define KINETRACK_IO_JSON_FILE_H_

#include <filesystem>
#include <memory>
#include <opencv2/core/persistence.hpp>
#include <string>
#include <vector>

namespace kinetrack {

class JsonFile {
 public:
  /// Reads and parses `path`. Throws Error naming the file if it is missing,
  /// not a regular file, not JSON, or nests deeper than 64 levels.
  explicit JsonFile(const std::filesystem::path &path);

  const std::filesystem::path &path() const { return path_; }
  /// The top-level value.
  cv::FileNode root() const { return storage_->root(); }

  /// The keys of a mapping, in file order (Error naming `where` if `node`
  /// is not a mapping).
  std::vector<std::string> Keys(const cv::FileNode &node,
                                const std::string &where) const;
  /// Exactly `n` finite numbers (a sequence), else Error naming `key`.
  std::vector<double> Numbers(const cv::FileNode &node, size_t n,
                              const std::string &key) const;
  /// One finite number, else Error naming `key`.
  double Number(const cv::FileNode &node, const std::string &key) const;
  /// An integer, else Error naming `key`.
  int Integer(const cv::FileNode &node, const std::string &key) const;

 private:
  std::filesystem::path path_;
  std::shared_ptr<cv::FileStorage> storage_;
};

}  // namespace kinetrack

#endif  // KINETRACK_IO_JSON_FILE_H_
