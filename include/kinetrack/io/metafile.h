// SPDX-License-Identifier: MIT
// Strict reading and writing of metafiles: OpenCV FileStorage YAML, as M3T
// writes them (`%YAML:1.2` header, `!!opencv-matrix` poses).
//
// Every component's Options struct lists its keys once, in a Visit() method:
//
//   template <typename Visitor> void Visit(Visitor &v) {
//     v.Required("load_directory", &load_directory);
//     v.Optional("load_index", &load_index);
//     v.InferablePath("geometry_path", &geometry_path, ".obj", true);
//   }
//
// The same list drives reading (MetafileReader), writing (MetafileWriter) and
// documentation checks (KeyLister), so the three cannot drift apart.
// A value of the wrong type is an error that names the file, the key and the
// expected type. A key the Options struct does not know follows the unknown-
// key policy (docs/config.md, "Unknown keys"): under kM3T (the default, so
// that M3T's own files run unchanged) a likely misspelling of a valid key is
// an error and any other unknown key a warning, reported once; under kStrict
// every unknown key is an error.
#ifndef KINETRACK_IO_METAFILE_H_
#define KINETRACK_IO_METAFILE_H_

#include <kinetrack/core/error.h>
#include <kinetrack/core/intrinsics.h>
#include <kinetrack/core/types.h>

#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/core/persistence.hpp>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

namespace kinetrack {

/// Enum options in metafiles. An enum E with a specialisation of
/// MetafileEnum<E> (its values, each with M3T's number and a name) is read
/// from either form, written the way M3T writes it (the number where the
/// enum has numbers, else the name) and listed with its values; any other
/// value is an error naming the valid ones.
template <typename E>
struct MetafileEnumValue {
  E value;
  int number;  ///< M3T's integer; -1: the enum is written by name
  const char *name;
  /// Another accepted spelling of a value listed before it (read, never
  /// written or listed among the choices).
  bool alias = false;
};
template <typename E>
struct MetafileEnum;  // static const std::vector<MetafileEnumValue<E>>
                      // &values()

template <typename E, typename = void>
struct IsMetafileEnum : std::false_type {};
template <typename E>
struct IsMetafileEnum<E, std::void_t<decltype(MetafileEnum<E>::values())>>
    : std::true_type {};

/// "0 (body), 1 (region)" or "cpu, opengl".
template <typename E>
std::string MetafileEnumChoices() {
  std::string text;
  for (const auto &v : MetafileEnum<E>::values()) {
    if (v.alias) continue;
    if (!text.empty()) text += ", ";
    text += v.number >= 0 ? std::to_string(v.number) + " (" + v.name + ")"
                          : std::string(v.name);
  }
  return text;
}
/// The value as a metafile holds it: M3T's number, or the name.
template <typename E>
std::string MetafileEnumText(E value) {
  for (const auto &v : MetafileEnum<E>::values())
    if (v.value == value)
      return v.number >= 0 ? std::to_string(v.number) : std::string(v.name);
  return "?";
}

/// Silhouette ids (M3T's id_type).
template <>
struct MetafileEnum<IDType> {
  static const std::vector<MetafileEnumValue<IDType>> &values() {
    static const std::vector<MetafileEnumValue<IDType>> kValues = {
        {IDType::kBody, 0, "body"}, {IDType::kRegion, 1, "region"}};
    return kValues;
  }
};

/// The literal M3T uses for "derive this path from the object's name".
inline constexpr const char *kInferFromName = "INFER_FROM_NAME";

/// How keys that no reader asks for are treated.
enum class UnknownKeyPolicy {
  /// M3T's behaviour, with a safety net: a key that nothing reads is a
  /// warning (M3T ignores it silently), unless it is within two edits of a
  /// key that is valid in its place, which is an error naming that key.
  kM3T,
  /// Every key that nothing reads is an error (for CI of users' configs).
  kStrict,
};

/// One key that no reader of its mapping asked for.
struct UnknownKey {
  std::filesystem::path file;
  std::string key;      ///< qualified, e.g. "Body[0].metafile_pat"
  std::string nearest;  ///< nearest valid key, empty if none is close
  std::string note;     ///< e.g. "an older M3T name of 'n_lines_max'..."
  bool error = false;   ///< a likely misspelling, or the strict policy
  /// "key 'x' has no effect (...)" / "unknown key 'x' (did you mean ...)".
  std::string Reason() const;
};

/// Classifies `key` of a mapping whose valid keys are `known`.
UnknownKey ClassifyUnknownKey(const std::filesystem::path &file,
                              const std::string &qualified_key,
                              const std::string &key,
                              const std::set<std::string> &known,
                              UnknownKeyPolicy policy);

/// While alive, collects the keys of every mapping that MetafileReader::
/// Finish() sees on this thread instead of judging each reader alone, so that
/// a file read by several objects (M3T configs name themselves as the
/// metafile of several entries) is judged once: a key counts as used if any
/// reader of that mapping asked for it. Findings() then lists each unused key
/// once. Scopes nest; the innermost is current.
class MetafileKeyAudit {
 public:
  explicit MetafileKeyAudit(UnknownKeyPolicy policy);
  ~MetafileKeyAudit();
  MetafileKeyAudit(const MetafileKeyAudit &) = delete;
  MetafileKeyAudit &operator=(const MetafileKeyAudit &) = delete;

  void Record(const std::filesystem::path &file, const std::string &prefix,
              const std::vector<std::string> &present,
              const std::set<std::string> &known);
  /// Unused keys in the order their files were first read.
  std::vector<UnknownKey> Findings() const;
  UnknownKeyPolicy policy() const { return policy_; }
  static MetafileKeyAudit *Current();

 private:
  struct Mapping {
    std::filesystem::path file;
    std::string prefix;
    std::vector<std::string> present;
    std::set<std::string> known;
  };
  UnknownKeyPolicy policy_;
  std::vector<Mapping> mappings_;
  std::map<std::pair<std::string, std::string>, size_t> index_;
  MetafileKeyAudit *previous_;
};

/// What a parsed YAML or JSON value is, for messages: "nothing", "the
/// integer 3", "the string 'x'", "a sequence of 4 items", "a mapping".
std::string DescribeFileNode(const cv::FileNode &node);

/// Reads the mapping at the root of a metafile, or a nested mapping of it.
class MetafileReader {
 public:
  /// Opens `path` (.yaml or .yml). `entry_name` is the name of the object the
  /// file describes; INFER_FROM_NAME paths resolve to
  /// `<dir>/<entry_name><ext>`. Throws Error if the file is missing, unreadable
  /// or not valid YAML.
  explicit MetafileReader(const std::filesystem::path &path,
                          std::string entry_name = {});
  /// Reads YAML text held in memory; `path` names it in messages and gives
  /// the directory that relative paths are resolved against.
  static MetafileReader FromString(const std::string &text,
                                   const std::filesystem::path &path,
                                   std::string entry_name = {});

  /// A reader over the mapping stored under `key` (throws if it is not one).
  MetafileReader Child(const std::string &key) const;
  /// Readers over the mappings of the sequence stored under `key` (a
  /// single mapping counts as a sequence of one); `label` prefixes keys in
  /// messages, e.g. "Body[0].".
  std::vector<MetafileReader> Items(const std::string &key) const;

  const std::filesystem::path &path() const { return file_; }
  std::filesystem::path directory() const { return file_.parent_path(); }
  const std::string &entry_name() const { return entry_name_; }
  bool Has(const std::string &key) const;
  std::vector<std::string> Keys() const;
  const cv::FileNode &node() const { return node_; }

  // Visitor interface (see the file comment).
  template <typename T>
  void Required(const char *key, T *value) {
    known_keys_.insert(key);
    if (!Read(key, value))
      throw Error(std::string("required key is missing (expected ") +
                      Expected(value) + ")",
                  file_, Qualified(key));
  }
  template <typename T>
  void Optional(const char *key, T *value) {
    known_keys_.insert(key);
    Read(key, value);
  }
  /// An enum (MetafileEnum): its number or its name.
  template <typename E, std::enable_if_t<IsMetafileEnum<E>::value, int> = 0>
  bool Read(const std::string &key, E *value) const {
    const cv::FileNode node = Get(key);
    if (node.empty() || node.isNone()) return false;
    const bool number = node.isInt();
    const std::string name = node.isString() ? std::string(node) : "";
    for (const auto &v : MetafileEnum<E>::values())
      if ((number && v.number >= 0 && static_cast<int>(node) == v.number) ||
          (!number && !name.empty() && name == v.name)) {
        *value = v.value;
        return true;
      }
    Fail(key, "expected one of " + MetafileEnumChoices<E>() + ", got '" +
                  (number            ? std::to_string(static_cast<int>(node))
                   : node.isString() ? name
                                     : std::string("a non-scalar")) +
                  "'");
  }
  void InferablePath(const char *key, std::filesystem::path *value,
                     const char *extension, bool required);

  /// Marks keys as known without reading them (for keys handled elsewhere).
  void Ignore(const char *key) { known_keys_.insert(key); }

  /// Judges the keys that no Required/Optional/Ignore call asked for: with a
  /// MetafileKeyAudit alive, hands them to it; otherwise applies kM3T at once
  /// (throws Error for a likely misspelling, logs a warning for the rest).
  void Finish() const;

  // Typed reads. Return false if the key is absent; throw Error with file and
  // key if the value has the wrong type or shape.
  bool Read(const std::string &key, bool *value) const;
  bool Read(const std::string &key, int *value) const;
  bool Read(const std::string &key, float *value) const;
  bool Read(const std::string &key, double *value) const;
  bool Read(const std::string &key, std::string *value) const;
  /// Relative paths are resolved against the metafile's directory.
  bool Read(const std::string &key, std::filesystem::path *value) const;
  bool Read(const std::string &key, std::vector<float> *value) const;
  bool Read(const std::string &key, std::vector<int> *value) const;
  bool Read(const std::string &key, std::vector<bool> *value) const;
  bool Read(const std::string &key, std::vector<std::string> *value) const;
  /// `!!opencv-matrix` 4x4 that must be rigid (re-orthonormalized on read).
  bool Read(const std::string &key, Transform3fA *value) const;
  bool Read(const std::string &key, Eigen::MatrixXf *value) const;
  /// {f_u, f_v, pp_x, pp_y, width, height}, all required.
  bool Read(const std::string &key, Intrinsics *value) const;
  /// A sequence of [x, y, z] sequences.
  bool Read(const std::string &key, std::vector<Eigen::Vector3f> *value) const;

  /// Error helper: "<file>: key '<prefix.key>': reason".
  [[noreturn]] void Fail(const std::string &key,
                         const std::string &reason) const;

 private:
  MetafileReader(std::shared_ptr<cv::FileStorage> storage, cv::FileNode node,
                 std::filesystem::path file, std::string key_prefix,
                 std::string entry_name);
  static MetafileReader Open(const std::string &text,
                             const std::filesystem::path &path,
                             std::string entry_name);
  std::string Qualified(const std::string &key) const;
  static const char *Expected(const bool *) { return "0 or 1"; }
  static const char *Expected(const int *) { return "an integer"; }
  static const char *Expected(const float *) { return "a number"; }
  static const char *Expected(const double *) { return "a number"; }
  static const char *Expected(const std::string *) { return "a string"; }
  static const char *Expected(const std::filesystem::path *) {
    return "a path";
  }
  static const char *Expected(const std::vector<float> *) {
    return "a sequence of numbers";
  }
  static const char *Expected(const std::vector<int> *) {
    return "a sequence of integers";
  }
  static const char *Expected(const std::vector<bool> *) {
    return "a sequence of 0/1 values";
  }
  static const char *Expected(const std::vector<std::string> *) {
    return "a sequence of strings";
  }
  static const char *Expected(const Transform3fA *) {
    return "a rigid 4x4 !!opencv-matrix";
  }
  static const char *Expected(const Eigen::MatrixXf *) {
    return "an !!opencv-matrix";
  }
  static const char *Expected(const Intrinsics *) {
    return "a mapping {f_u, f_v, pp_x, pp_y, width, height}";
  }
  static const char *Expected(const std::vector<Eigen::Vector3f> *) {
    return "a sequence of [x, y, z] points";
  }
  template <typename E, std::enable_if_t<IsMetafileEnum<E>::value, int> = 0>
  static std::string Expected(const E *) {
    return "one of " + MetafileEnumChoices<E>();
  }
  cv::FileNode Get(const std::string &key) const;
  double ReadNumber(const std::string &key, const cv::FileNode &node) const;
  std::filesystem::path ResolvePath(const std::string &text) const;

  std::shared_ptr<cv::FileStorage> storage_;
  cv::FileNode node_;
  std::filesystem::path file_;
  std::string key_prefix_;
  std::string entry_name_;
  std::set<std::string> known_keys_;
};

/// Writes a metafile that MetafileReader (and M3T) read back. The file is
/// written to a temporary name and renamed by Close(), so a crash never leaves
/// half a file.
class MetafileWriter {
 public:
  explicit MetafileWriter(const std::filesystem::path &path);
  ~MetafileWriter();
  MetafileWriter(const MetafileWriter &) = delete;
  MetafileWriter &operator=(const MetafileWriter &) = delete;

  template <typename T>
  void Required(const char *key, T *value) {
    Write(key, *value);
  }
  template <typename T>
  void Optional(const char *key, T *value) {
    Write(key, *value);
  }
  void InferablePath(const char *key, std::filesystem::path *value,
                     const char * /*extension*/, bool /*required*/) {
    Write(key, *value);
  }
  void Ignore(const char *) {}

  void Write(const std::string &key, bool value);
  void Write(const std::string &key, int value);
  void Write(const std::string &key, float value);
  void Write(const std::string &key, double value);
  void Write(const std::string &key, const std::string &value);
  /// Written absolute, so the file can be moved and still be read.
  void Write(const std::string &key, const std::filesystem::path &value);
  void Write(const std::string &key, const std::vector<float> &value);
  void Write(const std::string &key, const std::vector<int> &value);
  void Write(const std::string &key, const std::vector<bool> &value);
  void Write(const std::string &key, const std::vector<std::string> &value);
  void Write(const std::string &key, const Transform3fA &value);
  void Write(const std::string &key, const Eigen::MatrixXf &value);
  void Write(const std::string &key, const Intrinsics &value);
  void Write(const std::string &key, const std::vector<Eigen::Vector3f> &value);
  /// An enum (MetafileEnum) as M3T writes it: its number, else its name.
  template <typename E, std::enable_if_t<IsMetafileEnum<E>::value, int> = 0>
  void Write(const std::string &key, E value) {
    for (const auto &v : MetafileEnum<E>::values())
      if (v.value == value) {
        if (v.number >= 0)
          Write(key, v.number);
        else
          Write(key, std::string(v.name));
        return;
      }
  }

  /// Finishes the file and moves it into place. Throws Error on failure.
  void Close();

 private:
  std::filesystem::path path_;
  std::filesystem::path temporary_path_;
  cv::FileStorage storage_;
  bool closed_ = false;
};

/// Collects the keys an Options struct declares (for docs and tests).
class KeyLister {
 public:
  struct Key {
    std::string name;
    bool required;
    std::string type;           ///< e.g. "float", "pose (4x4 !!opencv-matrix)"
    std::string default_value;  ///< of a default-constructed Options struct
  };
  template <typename T>
  void Required(const char *key, T *value) {
    keys_.push_back({key, true, TypeName(value), Format(*value)});
  }
  template <typename T>
  void Optional(const char *key, T *value) {
    keys_.push_back({key, false, TypeName(value), Format(*value)});
  }
  void InferablePath(const char *key, std::filesystem::path *value,
                     const char *extension, bool required) {
    keys_.push_back(
        {key, required,
         std::string("path or INFER_FROM_NAME (<name>") + extension + ")",
         Format(*value)});
  }
  void Ignore(const char *key) { keys_.push_back({key, false, "", ""}); }
  const std::vector<Key> &keys() const { return keys_; }
  std::vector<std::string> names() const;

  static std::string TypeName(const bool *) { return "bool (0/1)"; }
  static std::string TypeName(const int *) { return "int"; }
  static std::string TypeName(const float *) { return "float"; }
  static std::string TypeName(const double *) { return "double"; }
  static std::string TypeName(const std::string *) { return "string"; }
  static std::string TypeName(const std::filesystem::path *) { return "path"; }
  static std::string TypeName(const std::vector<float> *) {
    return "list of float";
  }
  static std::string TypeName(const std::vector<int> *) {
    return "list of int";
  }
  static std::string TypeName(const std::vector<bool> *) {
    return "list of 0/1";
  }
  static std::string TypeName(const std::vector<std::string> *) {
    return "list of string";
  }
  static std::string TypeName(const Transform3fA *) {
    return "pose (4x4 !!opencv-matrix)";
  }
  static std::string TypeName(const Eigen::MatrixXf *) {
    return "!!opencv-matrix";
  }
  static std::string TypeName(const Intrinsics *) {
    return "{f_u, f_v, pp_x, pp_y, width, height}";
  }
  static std::string TypeName(const std::vector<Eigen::Vector3f> *) {
    return "list of [x, y, z]";
  }
  template <typename E, std::enable_if_t<IsMetafileEnum<E>::value, int> = 0>
  static std::string TypeName(const E *) {
    return "one of " + MetafileEnumChoices<E>();
  }
  template <typename E, std::enable_if_t<IsMetafileEnum<E>::value, int> = 0>
  static std::string Format(E value) {
    return MetafileEnumText(value);
  }
  static std::string Format(bool value);
  static std::string Format(int value);
  static std::string Format(float value);
  static std::string Format(double value);
  static std::string Format(const std::string &value);
  static std::string Format(const std::filesystem::path &value);
  static std::string Format(const std::vector<float> &value);
  static std::string Format(const std::vector<int> &value);
  static std::string Format(const std::vector<bool> &value);
  static std::string Format(const std::vector<std::string> &value);
  static std::string Format(const Transform3fA &value);
  static std::string Format(const Eigen::MatrixXf &value);
  static std::string Format(const Intrinsics &value);
  static std::string Format(const std::vector<Eigen::Vector3f> &value);

 private:
  std::vector<Key> keys_;
};

/// Reads an Options struct from a metafile: unknown keys are rejected and
/// Options::Validate() runs; every error names `path`.
/// Keys the file leaves out keep their values in `base` (the Options
/// defaults in the first form).
template <typename Options>
Options ReadOptionsFromMetafile(const std::filesystem::path &path,
                                const std::string &entry_name,
                                const Options &base) {
  MetafileReader reader(path, entry_name);
  Options options = base;
  options.Visit(reader);
  reader.Finish();
  try {
    options.Validate();
  } catch (const Error &error) {
    throw error.WithFile(path);
  }
  return options;
}

template <typename Options>
Options ReadOptionsFromMetafile(const std::filesystem::path &path,
                                const std::string &entry_name = {}) {
  return ReadOptionsFromMetafile(path, entry_name, Options{});
}

/// Writes an Options struct as a metafile.
template <typename Options>
void WriteOptionsToMetafile(const Options &options,
                            const std::filesystem::path &path) {
  MetafileWriter writer(path);
  Options copy = options;
  copy.Visit(writer);
  writer.Close();
}

/// The keys an Options struct declares.
template <typename Options>
std::vector<KeyLister::Key> OptionKeys() {
  KeyLister lister;
  Options options;
  options.Visit(lister);
  return lister.keys();
}

}  // namespace kinetrack

#endif  // KINETRACK_IO_METAFILE_H_
