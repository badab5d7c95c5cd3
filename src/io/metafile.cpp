// SPDX-License-Identifier: MIT
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/text.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/metafile.h>

#include <algorithm>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <mutex>
#include <opencv2/core.hpp>
#include <regex>
#include <sstream>

namespace kinetrack {
namespace fs = std::filesystem;
std::string DescribeFileNode(const cv::FileNode &node) {
  if (node.empty() || node.isNone()) return "nothing";
  if (node.isInt())
    return "the integer " + std::to_string(static_cast<int>(node));
  if (node.isReal()) {
    std::ostringstream out;
    out << "the number " << static_cast<double>(node);
    return out.str();
  }
  if (node.isString()) return "the string '" + node.string() + "'";
  if (node.isSeq())
    return "a sequence of " + std::to_string(node.size()) + " items";
  if (node.isMap()) return "a mapping";
  return "an unsupported value";
}

namespace {

bool IsMatrixNode(const cv::FileNode &node) {
  return node.isMap() && !node["rows"].empty() && !node["cols"].empty() &&
         !node["data"].empty();
}

// OpenCV parse errors read "... in function '<file>(<line>): <message>'".
std::string DescribeParseError(const cv::Exception &exception,
                               int line_offset) {
  static const std::regex pattern(R"(\((\d+)\): ([^']*)'?\s*$)");
  std::smatch match;
  const std::string text = exception.what();
  if (std::regex_search(text, match, pattern)) {
    const int line = std::stoi(match[1]) - line_offset;
    return "YAML syntax error at line " + std::to_string(std::max(line, 1)) +
           ": " + match[2].str();
  }
  return "YAML syntax error: " + exception.err;
}

}  // namespace

MetafileReader::MetafileReader(std::shared_ptr<cv::FileStorage> storage,
                               cv::FileNode node, fs::path file,
                               std::string key_prefix, std::string entry_name)
    : storage_(std::move(storage)),
      node_(std::move(node)),
      file_(std::move(file)),
      key_prefix_(std::move(key_prefix)),
      entry_name_(std::move(entry_name)) {}

MetafileReader::MetafileReader(const fs::path &path, std::string entry_name)
    : MetafileReader([&] {
        const std::string extension = path.extension().string();
        if (extension != ".yaml" && extension != ".yml")
          throw Error("expected a YAML metafile ending in .yaml or .yml", path);
        std::error_code error;
        if (!fs::exists(path, error)) throw Error("file does not exist", path);
        if (fs::is_directory(path, error))
          throw Error("expected a file, found a directory", path);
        return Open(ReadFileToString(path), path, entry_name);
      }()) {}

MetafileReader MetafileReader::FromString(const std::string &text,
                                          const fs::path &path,
                                          std::string entry_name) {
  return Open(text, path, std::move(entry_name));
}

namespace {
// What OpenCV's parser cannot take safely: NUL bytes (it stops reading at
// the first one, silently dropping the rest) and deep nesting (its
// recursive parser overflows the stack, around 50,000 levels).
constexpr int kMaxNesting = 200;

int LineOf(const std::string &text, size_t offset) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + offset, '\n'));
}

// A line indented less than the file's first key is invalid YAML, on which
// OpenCV's parser can loop forever (found by fuzz/metafile_fuzzer: "  a: 1\n
// b:\n- 1"): said here instead.
void CheckRootIndentation(const std::string &text, const fs::path &path) {
  int root = -1, root_line = 0, line_number = 0;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++line_number;
    size_t first = start;
    while (first < end && text[first] == ' ') ++first;
    // Directives (%) only precede the document; after its first key a
    // line in column 0 is content (and "% d-" there hangs OpenCV too).
    const bool content =
        first < end && text[first] != '#' && text[first] != '\r' &&
        !(first == start && ((root < 0 && text[first] == '%') ||
                             text.compare(start, 3, "---") == 0 ||
                             text.compare(start, 3, "...") == 0));
    if (content) {
      const int indentation = static_cast<int>(first - start);
      if (root < 0) {
        root = indentation;
        root_line = line_number;
        if (root == 0) return;  // nothing can be indented less
      } else if (indentation < root) {
        throw Error("line " + std::to_string(line_number) +
                        " is indented less than the first key (line " +
                        std::to_string(root_line) + ", " +
                        std::to_string(root) +
                        " spaces); the top-level keys must start in the "
                        "same column",
                    path);
      }
    }
    start = end + 1;
  }
}

// Content on a document marker's line ("--- a: 1", "---L: 2"): OpenCV's
// parser reads only part of such a document and can loop forever on it
// (found by fuzz/metafile_fuzzer: "--- L:2\n--@-\nx"). Neither M3T nor
// kinetrack writes one.
//
// A metafile is one YAML document. OpenCV reads only the first of several
// (a second "---" document was dropped unread), and content after a
// document end "..." can loop its parser forever (found by
// fuzz/pose_file_fuzzer through a calibration file: "---\n...\n-\n").
void CheckDocumentMarkers(const std::string &text, const fs::path &path) {
  size_t start = 0;
  int line_number = 0;
  int content_line = 0, end_line = 0;  // first content line, "..." line
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++line_number;
    size_t first = start;
    while (first < end &&
           (text[first] == ' ' || text[first] == '\t' || text[first] == '\r'))
      ++first;
    const bool blank = first == end || text[first] == '#';
    const bool directive = first == start && text[first] == '%' &&
                           content_line == 0 && end_line == 0;
    const bool document_start = text.compare(start, 3, "---") == 0;
    const bool document_end = text.compare(start, 3, "...") == 0;
    if (!blank && end_line > 0)
      throw Error("line " + std::to_string(line_number) +
                      " follows the end of the document ('...' on line " +
                      std::to_string(end_line) +
                      "); a metafile holds one YAML document",
                  path);
    if (document_start && content_line > 0)
      throw Error("line " + std::to_string(line_number) +
                      " starts a second YAML document (the first has "
                      "content from line " +
                      std::to_string(content_line) +
                      "); a metafile holds one document, and OpenCV would "
                      "ignore the second",
                  path);
    if (document_end) end_line = line_number;
    if (!blank && !directive && !document_start && !document_end &&
        content_line == 0)
      content_line = line_number;
    for (const char *marker : {"---", "..."}) {
      if (text.compare(start, 3, marker) != 0) continue;
      size_t rest = start + 3;
      // A comment needs a space before its '#' ("...#x" hangs OpenCV too,
      // found by fuzz/metafile_fuzzer).
      const bool separated = rest >= end || text[rest] == ' ' ||
                             text[rest] == '\t' || text[rest] == '\r';
      while (rest < end && (text[rest] == ' ' || text[rest] == '\r')) ++rest;
      if (!separated || (rest < end && text[rest] != '#'))
        throw Error("line " + std::to_string(line_number) +
                        " has content "
                        "after the document marker '" +
                        marker + "'; put '" + marker + "' on a line of its own",
                    path);
    }
    start = end + 1;
  }
}

void CheckMetafileText(const std::string &text, const fs::path &path) {
  const size_t nul = text.find('\0');
  if (nul != std::string::npos)
    throw Error("contains a NUL byte (line " + std::to_string(LineOf(text, nul)) +
                    "); a metafile is YAML text, and everything after the NUL "
                    "would be ignored",
                path);
  CheckDocumentMarkers(text, path);
  CheckRootIndentation(text, path);
  // Flow nesting ([ { ) outside quotes and comments, and block nesting
  // (indentation, and "- " items opened on one line).
  int flow = 0;
  char quote = 0;
  bool comment = false;
  bool line_start = true;
  int block = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      comment = false;
      line_start = true;
      block = 0;
      if (quote == '\'') quote = 0;
      continue;
    }
    if (comment) continue;
    if (line_start) {
      if (c == ' ') {
        ++block;
      } else if (c == '-' && i + 1 < text.size() && text[i + 1] == ' ') {
        block += 2;
        ++i;
      } else {
        line_start = false;
      }
      if (block / 2 > kMaxNesting)
        throw Error("nests deeper than " + std::to_string(kMaxNesting) +
                        " levels (line " + std::to_string(LineOf(text, i)) +
                        "); no configuration needs that",
                    path);
      if (line_start) continue;
    }
    if (quote) {
      if (c == '\\' && quote == '"') ++i;
      else if (c == quote) quote = 0;
      continue;
    }
    if (c == '"' || c == '\'') quote = c;
    else if (c == '#') comment = true;
    else if (c == '[' || c == '{') {
      if (++flow > kMaxNesting)
        throw Error("nests deeper than " + std::to_string(kMaxNesting) +
                        " levels (line " + std::to_string(LineOf(text, i)) +
                        "); no configuration needs that",
                    path);
    } else if ((c == ']' || c == '}') && flow > 0) {
      --flow;
    }
  }
}
}  // namespace

namespace {
// Keys given twice in one mapping: OpenCV (and so M3T) uses the first and
// drops the rest unread. Reported once per file and key: a warning, or an
// error under the strict policy.
void ReportDuplicateKeys(const cv::FileNode &node, const std::string &prefix,
                         const fs::path &path, int depth) {
  if (depth > 64) return;
  if (node.isMap()) {
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const cv::FileNode child = *it;
      const std::string key = child.name();
      const std::string qualified = prefix.empty() ? key : prefix + "." + key;
      if (!seen.insert(key).second) {
        const std::string reason =
            "key '" + qualified +
            "' is given twice; the first is used and this one is ignored, as "
            "M3T does (merge them into one)";
        const MetafileKeyAudit *audit = MetafileKeyAudit::Current();
        if (audit && audit->policy() == UnknownKeyPolicy::kStrict)
          throw Error(reason, path);
        static std::mutex mutex;
        static std::set<std::pair<std::string, std::string>> reported;
        std::lock_guard<std::mutex> lock(mutex);
        if (reported.emplace(path.string(), qualified).second)
          KINETRACK_LOG(kWarning) << path.string() << ": " << reason;
        continue;
      }
      ReportDuplicateKeys(child, qualified, path, depth + 1);
    }
  } else if (node.isSeq()) {
    for (size_t i = 0; i < node.size(); ++i)
      ReportDuplicateKeys(node[static_cast<int>(i)],
                          prefix + "[" + std::to_string(i) + "]", path,
                          depth + 1);
  }
}
}  // namespace

MetafileReader MetafileReader::Open(const std::string &text,
                                    const fs::path &path,
                                    std::string entry_name) {
  CheckMetafileText(text, path);
  // OpenCV needs the %YAML directive; accept plain YAML files by adding it.
  std::string content = text;
  int line_offset = 0;
  if (content.rfind("%YAML", 0) != 0) {
    content = "%YAML:1.0\n" + content;
    line_offset = 1;
  }
  auto storage = std::make_shared<cv::FileStorage>();
  try {
    storage->open(content, cv::FileStorage::READ | cv::FileStorage::MEMORY |
                               cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception &exception) {
    throw Error(DescribeParseError(exception, line_offset), path);
  } catch (const std::exception &exception) {
    // OpenCV's parser fails on some malformed files with a standard
    // exception (std::length_error, found by fuzz/metafile_fuzzer).
    throw Error(std::string("could not parse file as YAML (the parser "
                            "failed: ") +
                    exception.what() +
                    "); check its indentation, colons and quotes",
                path);
  }
  if (!storage->isOpened()) throw Error("could not parse file as YAML", path);
  cv::FileNode root = storage->root();
  if (!root.empty() && !root.isNone() && !root.isMap())
    throw Error(
        "expected a mapping of keys to values at the top level, found " +
            DescribeFileNode(root),
        path);
  fs::path absolute =
      path.empty() ? path : fs::absolute(path).lexically_normal();
  ReportDuplicateKeys(root, "", absolute, 0);
  return MetafileReader(storage, root, absolute, "", std::move(entry_name));
}

MetafileReader MetafileReader::Child(const std::string &key) const {
  cv::FileNode node = Get(key);
  if (!node.isMap())
    Fail(key, "expected a mapping, found " + DescribeFileNode(node));
  return MetafileReader(storage_, node, file_, Qualified(key) + ".",
                        entry_name_);
}

std::vector<MetafileReader> MetafileReader::Items(
    const std::string &key) const {
  const cv::FileNode node = Get(key);
  std::vector<MetafileReader> items;
  if (node.empty() || node.isNone()) return items;
  if (node.isMap()) {
    items.push_back(Child(key));
    return items;
  }
  if (!node.isSeq())
    Fail(key,
         "expected a sequence of entries, found " + DescribeFileNode(node));
  int index = 0;
  for (const cv::FileNode &item : node) {
    const std::string label =
        Qualified(key) + "[" + std::to_string(index++) + "]";
    if (!item.isMap())
      throw Error("expected an entry with keys such as name: ..., found " +
                      DescribeFileNode(item),
                  file_, label);
    items.push_back(
        MetafileReader(storage_, item, file_, label + ".", entry_name_));
  }
  return items;
}

std::string MetafileReader::Qualified(const std::string &key) const {
  return key_prefix_ + key;
}

void MetafileReader::Fail(const std::string &key,
                          const std::string &reason) const {
  throw Error(reason, file_, Qualified(key));
}

bool MetafileReader::Has(const std::string &key) const {
  if (!node_.isMap()) return false;
  const cv::FileNode node = node_[key];
  return !node.empty() && !node.isNone();
}

std::vector<std::string> MetafileReader::Keys() const {
  if (!node_.isMap()) return {};
  return node_.keys();
}

cv::FileNode MetafileReader::Get(const std::string &key) const {
  if (!node_.isMap()) return cv::FileNode();
  return node_[key];
}

void MetafileReader::Finish() const {
  if (MetafileKeyAudit *audit = MetafileKeyAudit::Current()) {
    audit->Record(file_, key_prefix_, Keys(), known_keys_);
    return;
  }
  for (const std::string &key : Keys()) {
    if (known_keys_.count(key)) continue;
    const UnknownKey unknown = ClassifyUnknownKey(
        file_, Qualified(key), key, known_keys_, UnknownKeyPolicy::kM3T);
    if (unknown.error) throw Error(unknown.Reason(), file_, Qualified(key));
    KINETRACK_LOG(kWarning) << file_.string() << ": " << unknown.Reason();
  }
}

namespace {
// Keys that M3T's own files still carry from older versions; M3T ignores
// them, and so do we (with a warning naming the key that replaced them).
const std::map<std::string, std::string> &ObsoleteM3TKeys() {
  static const std::map<std::string, std::string> keys = {
      {"n_lines", "n_lines_max"},
      {"n_points", "n_points_max"},
      {"min_n_unoccluded_lines", "min_n_unoccluded_points"},
  };
  return keys;
}
}  // namespace

UnknownKey ClassifyUnknownKey(const fs::path &file,
                              const std::string &qualified_key,
                              const std::string &key,
                              const std::set<std::string> &known,
                              UnknownKeyPolicy policy) {
  UnknownKey unknown;
  unknown.file = file;
  unknown.key = qualified_key;
  const auto obsolete = ObsoleteM3TKeys().find(key);
  if (obsolete != ObsoleteM3TKeys().end() && known.count(obsolete->second)) {
    unknown.nearest = obsolete->second;
    unknown.note = "an older M3T name of '" + obsolete->second +
                   "', which M3T ignores too";
    unknown.error = policy == UnknownKeyPolicy::kStrict;
    return unknown;
  }
  // The suggestion as everywhere else (NearestWord); within two edits, and
  // fewer than half the key's letters, it is taken for a misspelling.
  unknown.nearest =
      NearestWord(key, std::vector<std::string>(known.begin(), known.end()));
  const int distance =
      unknown.nearest.empty() ? -1 : EditDistance(key, unknown.nearest);
  const bool misspelling = distance >= 0 && distance <= 2 &&
                           2 * distance < static_cast<int>(key.size());
  unknown.error = misspelling || policy == UnknownKeyPolicy::kStrict;
  return unknown;
}

std::string UnknownKey::Reason() const {
  const std::string hint =
      nearest.empty() ? "" : " (did you mean '" + nearest + "'?)";
  if (!note.empty()) return "key '" + key + "' has no effect: " + note;
  if (error) return "unknown key '" + key + "'" + hint;
  return "key '" + key + "' has no effect (nothing reads it)" + hint;
}

namespace {
thread_local MetafileKeyAudit *current_audit = nullptr;
}

MetafileKeyAudit::MetafileKeyAudit(UnknownKeyPolicy policy)
    : policy_(policy), previous_(current_audit) {
  current_audit = this;
}

MetafileKeyAudit::~MetafileKeyAudit() { current_audit = previous_; }

MetafileKeyAudit *MetafileKeyAudit::Current() { return current_audit; }

void MetafileKeyAudit::Record(const fs::path &file, const std::string &prefix,
                              const std::vector<std::string> &present,
                              const std::set<std::string> &known) {
  std::error_code error;
  fs::path canonical = fs::weakly_canonical(file, error);
  if (error) canonical = file;
  const auto key = std::make_pair(canonical.string(), prefix);
  auto [it, inserted] = index_.emplace(key, mappings_.size());
  if (inserted) mappings_.push_back({file, prefix, present, {}});
  mappings_[it->second].known.insert(known.begin(), known.end());
}

std::vector<UnknownKey> MetafileKeyAudit::Findings() const {
  std::vector<UnknownKey> findings;
  for (const Mapping &mapping : mappings_)
    for (const std::string &key : mapping.present)
      if (!mapping.known.count(key))
        findings.push_back(ClassifyUnknownKey(mapping.file,
                                              mapping.prefix + key, key,
                                              mapping.known, policy_));
  return findings;
}

double MetafileReader::ReadNumber(const std::string &key,
                                  const cv::FileNode &node) const {
  if (node.isInt()) return static_cast<int>(node);
  if (node.isReal()) {
    const double value = static_cast<double>(node);
    if (!std::isfinite(value))
      Fail(key, "expected a finite number, found " + DescribeFileNode(node));
    return value;
  }
  Fail(key, "expected a number, found " + DescribeFileNode(node));
}

bool MetafileReader::Read(const std::string &key, bool *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  if (node.isInt()) {
    const int number = static_cast<int>(node);
    if (number != 0 && number != 1)
      Fail(key,
           "expected 0 or 1 (or true/false), found " + DescribeFileNode(node));
    *value = number == 1;
    return true;
  }
  if (node.isString()) {
    const std::string text = node.string();
    if (text == "true" || text == "True" || text == "TRUE") {
      *value = true;
      return true;
    }
    if (text == "false" || text == "False" || text == "FALSE") {
      *value = false;
      return true;
    }
  }
  Fail(key, "expected 0 or 1 (or true/false), found " + DescribeFileNode(node));
}

bool MetafileReader::Read(const std::string &key, int *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  if (node.isReal()) {
    const double number = static_cast<double>(node);
    if (std::isfinite(number) && number == std::round(number) &&
        std::abs(number) < 2e9) {
      *value = static_cast<int>(number);
      return true;
    }
  }
  if (!node.isInt())
    Fail(key, "expected an integer, found " + DescribeFileNode(node));
  *value = static_cast<int>(node);
  return true;
}

bool MetafileReader::Read(const std::string &key, float *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  const double number = ReadNumber(key, node);
  if (std::abs(number) > std::numeric_limits<float>::max())
    Fail(key,
         "number out of single-precision range: " + DescribeFileNode(node));
  *value = static_cast<float>(number);
  return true;
}

bool MetafileReader::Read(const std::string &key, double *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  *value = ReadNumber(key, node);
  return true;
}

bool MetafileReader::Read(const std::string &key, std::string *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  if (!node.isString())
    Fail(key, "expected a string, found " + DescribeFileNode(node));
  *value = node.string();
  return true;
}

fs::path MetafileReader::ResolvePath(const std::string &text) const {
  if (text.empty()) return {};
  fs::path path(text);
  if (path.is_relative() && !file_.empty())
    path = (file_.parent_path() / path).lexically_normal();
  return path;
}

bool MetafileReader::Read(const std::string &key, fs::path *value) const {
  std::string text;
  if (!Read(key, &text)) return false;
  *value = ResolvePath(text);
  return true;
}

void MetafileReader::InferablePath(const char *key, fs::path *value,
                                   const char *extension, bool required) {
  known_keys_.insert(key);
  std::string text;
  if (!Read(key, &text)) {
    if (required)
      throw Error(std::string("required key is missing (expected a path or ") +
                      kInferFromName + ")",
                  file_, Qualified(key));
    return;
  }
  if (text == kInferFromName) {
    if (entry_name_.empty())
      Fail(key, std::string(kInferFromName) +
                    " needs the name of the object this metafile describes");
    *value = file_.parent_path() / (entry_name_ + extension);
    return;
  }
  *value = ResolvePath(text);
}

namespace {
template <typename T, typename ReadItem>
bool ReadSequence(const cv::FileNode &node, std::vector<T> *value,
                  ReadItem read_item) {
  if (node.empty() || node.isNone()) return false;
  std::vector<T> result;
  if (node.isSeq()) {
    for (const cv::FileNode &item : node) result.push_back(read_item(item));
  } else {
    // A single value is a sequence of one (M3T accepts both).
    result.push_back(read_item(node));
  }
  *value = std::move(result);
  return true;
}
}  // namespace

bool MetafileReader::Read(const std::string &key,
                          std::vector<float> *value) const {
  return ReadSequence<float>(Get(key), value, [&](const cv::FileNode &item) {
    if (!item.isInt() && !item.isReal())
      Fail(key, "expected a sequence of numbers, found an item that is " +
                    DescribeFileNode(item));
    return static_cast<float>(ReadNumber(key, item));
  });
}

bool MetafileReader::Read(const std::string &key,
                          std::vector<int> *value) const {
  return ReadSequence<int>(Get(key), value, [&](const cv::FileNode &item) {
    if (!item.isInt())
      Fail(key, "expected a sequence of integers, found an item that is " +
                    DescribeFileNode(item));
    return static_cast<int>(item);
  });
}

bool MetafileReader::Read(const std::string &key,
                          std::vector<bool> *value) const {
  return ReadSequence<bool>(Get(key), value, [&](const cv::FileNode &item) {
    if (item.isInt() &&
        (static_cast<int>(item) == 0 || static_cast<int>(item) == 1))
      return static_cast<int>(item) == 1;
    if (item.isString() &&
        (item.string() == "true" || item.string() == "false"))
      return item.string() == "true";
    Fail(key, "expected a sequence of 0/1 values, found an item that is " +
                  DescribeFileNode(item));
  });
}

bool MetafileReader::Read(const std::string &key,
                          std::vector<std::string> *value) const {
  return ReadSequence<std::string>(
      Get(key), value, [&](const cv::FileNode &item) {
        if (!item.isString())
          Fail(key, "expected a sequence of strings, found an item that is " +
                        DescribeFileNode(item));
        return item.string();
      });
}

bool MetafileReader::Read(const std::string &key,
                          Eigen::MatrixXf *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  if (!IsMatrixNode(node))
    Fail(key,
         "expected an !!opencv-matrix with rows, cols, dt and data, found " +
             DescribeFileNode(node));
  // rows and cols are checked against data before OpenCV allocates
  // rows x cols (a mistyped size would otherwise ask for gigabytes).
  const cv::FileNode data = node["data"];
  for (const char *size : {"rows", "cols"}) {
    const cv::FileNode n = node[size];
    if (!n.isInt() || static_cast<int>(n) < 1 || static_cast<int>(n) > 100000)
      Fail(key, std::string("invalid !!opencv-matrix: ") + size +
                    " must be a whole number in 1..100000, found " +
                    DescribeFileNode(n));
  }
  const int rows = static_cast<int>(node["rows"]);
  const int cols = static_cast<int>(node["cols"]);
  const size_t n_data = data.isSeq() ? data.size() : 1;
  if (static_cast<size_t>(rows) * static_cast<size_t>(cols) != n_data)
    Fail(key, "invalid !!opencv-matrix: data holds " + std::to_string(n_data) +
                  " values, not rows x cols = " + std::to_string(rows) + "x" +
                  std::to_string(cols));
  cv::Mat matrix;
  try {
    node >> matrix;
  } catch (const cv::Exception &exception) {
    Fail(key, "invalid !!opencv-matrix: " + exception.err);
  }
  if (matrix.empty() || matrix.rows != rows || matrix.cols != cols ||
      matrix.channels() != 1)
    Fail(key, "invalid !!opencv-matrix: data does not hold rows x cols = " +
                  std::to_string(rows) + "x" + std::to_string(cols) +
                  " values");
  matrix.convertTo(matrix, CV_32F);
  value->resize(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) (*value)(r, c) = matrix.at<float>(r, c);
  if (!value->allFinite()) Fail(key, "matrix holds non-finite values");
  return true;
}

bool MetafileReader::Read(const std::string &key, Transform3fA *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  Eigen::MatrixXf matrix;
  if (node.isSeq() && node.size() == 16) {
    // Convenience: a plain row-major sequence of 16 numbers.
    std::vector<float> numbers;
    Read(key, &numbers);
    matrix =
        Eigen::Map<Eigen::Matrix<float, 4, 4, Eigen::RowMajor>>(numbers.data());
  } else {
    Read(key, &matrix);
  }
  if (matrix.rows() != 4 || matrix.cols() != 4)
    Fail(key, "expected a 4x4 pose matrix, found " +
                  std::to_string(matrix.rows()) + "x" +
                  std::to_string(matrix.cols()));
  const Eigen::Matrix4f pose = matrix;
  if (!IsRigid(pose)) {
    std::ostringstream out;
    out << "not a rigid transformation: the rotation part must be orthonormal "
           "with determinant +1 and the last row 0 0 0 1; found\n"
        << pose;
    Fail(key, out.str());
  }
  *value = PoseFromMatrix(pose);
  return true;
}

bool MetafileReader::Read(const std::string &key, Intrinsics *value) const {
  if (!Has(key)) return false;
  MetafileReader child = Child(key);
  Intrinsics intrinsics;
  child.Required("f_u", &intrinsics.f_u);
  child.Required("f_v", &intrinsics.f_v);
  child.Required("pp_x", &intrinsics.pp_x);
  child.Required("pp_y", &intrinsics.pp_y);
  child.Required("width", &intrinsics.width);
  child.Required("height", &intrinsics.height);
  child.Finish();
  try {
    intrinsics.Validate();
  } catch (const Error &error) {
    Fail(key, error.reason());
  }
  *value = intrinsics;
  return true;
}

bool MetafileReader::Read(const std::string &key,
                          std::vector<Eigen::Vector3f> *value) const {
  const cv::FileNode node = Get(key);
  if (node.empty() || node.isNone()) return false;
  if (!node.isSeq())
    Fail(key, "expected a sequence of [x, y, z] points, found " +
                  DescribeFileNode(node));
  std::vector<Eigen::Vector3f> points;
  for (const cv::FileNode &item : node) {
    if (!item.isSeq() || item.size() != 3)
      Fail(key,
           "expected a sequence of [x, y, z] points, found an item that is " +
               DescribeFileNode(item));
    Eigen::Vector3f point;
    for (int i = 0; i < 3; ++i)
      point(i) = static_cast<float>(ReadNumber(key, item[i]));
    points.push_back(point);
  }
  *value = std::move(points);
  return true;
}

// ---------------------------------------------------------------------------

MetafileWriter::MetafileWriter(const fs::path &path) : path_(path) {
  temporary_path_ = TemporarySiblingPath(path);
  std::error_code error;
  if (!path.parent_path().empty())
    fs::create_directories(path.parent_path(), error);
  try {
    storage_.open(temporary_path_.string(),
                  cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception &exception) {
    throw Error("could not open for writing: " + exception.err, path);
  }
  if (!storage_.isOpened()) throw Error("could not open for writing", path);
}

MetafileWriter::~MetafileWriter() {
  if (!closed_) {
    storage_.release();
    std::error_code error;
    fs::remove(temporary_path_, error);
  }
}

void MetafileWriter::Write(const std::string &key, bool value) {
  storage_ << key << static_cast<int>(value);
}
void MetafileWriter::Write(const std::string &key, int value) {
  storage_ << key << value;
}
void MetafileWriter::Write(const std::string &key, float value) {
  storage_ << key << static_cast<double>(value);
}
void MetafileWriter::Write(const std::string &key, double value) {
  storage_ << key << value;
}
void MetafileWriter::Write(const std::string &key, const std::string &value) {
  storage_ << key << value;
}
void MetafileWriter::Write(const std::string &key, const fs::path &value) {
  if (value.empty() || value == kInferFromName)
    storage_ << key << value.string();
  else
    storage_ << key << fs::absolute(value).lexically_normal().string();
}
void MetafileWriter::Write(const std::string &key,
                           const std::vector<float> &value) {
  storage_ << key << "[";
  for (float v : value) storage_ << static_cast<double>(v);
  storage_ << "]";
}
void MetafileWriter::Write(const std::string &key,
                           const std::vector<int> &value) {
  storage_ << key << "[";
  for (int v : value) storage_ << v;
  storage_ << "]";
}
void MetafileWriter::Write(const std::string &key,
                           const std::vector<bool> &value) {
  storage_ << key << "[";
  for (bool v : value) storage_ << static_cast<int>(v);
  storage_ << "]";
}
void MetafileWriter::Write(const std::string &key,
                           const std::vector<std::string> &value) {
  storage_ << key << "[";
  for (const auto &v : value) storage_ << v;
  storage_ << "]";
}
void MetafileWriter::Write(const std::string &key, const Transform3fA &value) {
  cv::Mat matrix(4, 4, CV_64F);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) matrix.at<double>(r, c) = value.matrix()(r, c);
  storage_ << key << matrix;
}
void MetafileWriter::Write(const std::string &key,
                           const Eigen::MatrixXf &value) {
  cv::Mat matrix(static_cast<int>(value.rows()), static_cast<int>(value.cols()),
                 CV_32F);
  for (int r = 0; r < value.rows(); ++r)
    for (int c = 0; c < value.cols(); ++c) matrix.at<float>(r, c) = value(r, c);
  storage_ << key << matrix;
}
void MetafileWriter::Write(const std::string &key, const Intrinsics &value) {
  storage_ << key << "{";
  storage_ << "f_u" << static_cast<double>(value.f_u);
  storage_ << "f_v" << static_cast<double>(value.f_v);
  storage_ << "pp_x" << static_cast<double>(value.pp_x);
  storage_ << "pp_y" << static_cast<double>(value.pp_y);
  storage_ << "width" << value.width;
  storage_ << "height" << value.height;
  storage_ << "}";
}
void MetafileWriter::Write(const std::string &key,
                           const std::vector<Eigen::Vector3f> &value) {
  storage_ << key << "[";
  for (const auto &point : value) {
    storage_ << "[:" << static_cast<double>(point.x())
             << static_cast<double>(point.y()) << static_cast<double>(point.z())
             << "]";
  }
  storage_ << "]";
}

void MetafileWriter::Close() {
  if (closed_) return;
  storage_.release();
  closed_ = true;
  std::error_code error;
  fs::rename(temporary_path_, path_, error);
  if (error) {
    fs::remove(temporary_path_, error);
    throw Error("could not write file: " + error.message(), path_);
  }
}

std::string KeyLister::Format(bool value) { return value ? "1" : "0"; }
std::string KeyLister::Format(int value) { return std::to_string(value); }
std::string KeyLister::Format(float value) {
  std::ostringstream out;
  out << value;
  return out.str();
}
std::string KeyLister::Format(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}
std::string KeyLister::Format(const std::string &value) {
  return "\"" + value + "\"";
}
std::string KeyLister::Format(const fs::path &value) {
  return value.empty() ? "(none)" : value.string();
}
namespace {
template <typename T>
std::string FormatList(const std::vector<T> &values) {
  std::ostringstream out;
  out << "[";
  for (size_t i = 0; i < values.size(); ++i)
    out << (i ? ", " : "") << values[i];
  out << "]";
  return out.str();
}
}  // namespace
std::string KeyLister::Format(const std::vector<float> &value) {
  return FormatList(value);
}
std::string KeyLister::Format(const std::vector<int> &value) {
  return FormatList(value);
}
std::string KeyLister::Format(const std::vector<bool> &value) {
  std::vector<int> ints(value.begin(), value.end());
  return FormatList(ints);
}
std::string KeyLister::Format(const std::vector<std::string> &value) {
  return FormatList(value);
}
std::string KeyLister::Format(const Transform3fA &value) {
  return value.isApprox(Transform3fA::Identity()) ? "identity" : "(pose)";
}
std::string KeyLister::Format(const Eigen::MatrixXf &value) {
  return value.size() == 0 ? "(none)" : "(matrix)";
}
std::string KeyLister::Format(const Intrinsics &value) {
  return value.width > 0 ? value.ToString() : "(none)";
}
std::string KeyLister::Format(const std::vector<Eigen::Vector3f> &value) {
  return value.empty() ? "[]" : "(points)";
}

std::vector<std::string> KeyLister::names() const {
  std::vector<std::string> result;
  for (const auto &key : keys_) result.push_back(key.name);
  return result;
}

}  // namespace kinetrack
