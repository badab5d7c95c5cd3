// SPDX-License-Identifier: MIT
// Whole-file reads and crash-safe writes, hashing, and bounds-checked binary
// serialization for caches (model files).
#ifndef KINETRACK_IO_BINARY_FILE_H_
#define KINETRACK_IO_BINARY_FILE_H_

#include <kinetrack/core/error.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <type_traits>
#include <vector>

namespace kinetrack {

/// Types whose bytes can be copied as they are: trivially copyable types and
/// fixed-size Eigen matrices of them.
template <typename T>
struct IsPlainBytes : std::is_trivially_copyable<T> {};
template <typename Scalar, int Rows, int Cols, int Options, int MaxRows,
          int MaxCols>
struct IsPlainBytes<
    Eigen::Matrix<Scalar, Rows, Cols, Options, MaxRows, MaxCols>>
    : std::integral_constant<bool,
                             Rows != Eigen::Dynamic && Cols != Eigen::Dynamic &&
                                 std::is_trivially_copyable<Scalar>::value> {};
template <typename T, size_t N>
struct IsPlainBytes<std::array<T, N>> : IsPlainBytes<T> {};

/// The whole file; throws Error naming the file if it cannot be read.
/// Throws Error for a missing file, a directory or anything but a regular
/// file (a FIFO would block forever).
std::string ReadFileToString(const std::filesystem::path &path);
/// "a FIFO (named pipe)", "a directory", ... for messages.
std::string DescribeFileType(const std::filesystem::path &path);

/// A unique name next to `path` (same directory, so rename is atomic).
std::filesystem::path TemporarySiblingPath(const std::filesystem::path &path);

/// Writes `bytes` to a temporary sibling, flushes, and renames it to `path`:
/// readers see the old file or the complete new one, never half a file.
void WriteFileAtomically(const std::filesystem::path &path,
                         const std::string &bytes);

/// 64-bit FNV-1a, for cache keys (not for security).
class Hasher {
 public:
  void Add(const void *data, size_t size);
  template <typename T>
  void Add(const T &value) {
    static_assert(IsPlainBytes<T>::value, "plain values only");
    Add(&value, sizeof(T));
  }
  void Add(const std::string &text) {
    Add(text.size());
    Add(text.data(), text.size());
  }
  template <typename T>
  void AddVector(const std::vector<T> &values) {
    Add(values.size());
    if (!values.empty()) Add(values.data(), values.size() * sizeof(T));
  }
  uint64_t digest() const { return state_; }

 private:
  uint64_t state_ = 14695981039346656037ull;
};

/// Appends plain values to a byte buffer.
class BinaryWriter {
 public:
  template <typename T>
  void Write(const T &value) {
    static_assert(IsPlainBytes<T>::value, "plain values only");
    const auto *bytes = reinterpret_cast<const char *>(&value);
    buffer_.append(bytes, sizeof(T));
  }
  void Write(const std::string &text) {
    Write<uint64_t>(text.size());
    buffer_.append(text);
  }
  template <typename T>
  void WriteVector(const std::vector<T> &values) {
    static_assert(IsPlainBytes<T>::value, "plain values only");
    Write<uint64_t>(values.size());
    if (!values.empty())
      buffer_.append(reinterpret_cast<const char *>(values.data()),
                     values.size() * sizeof(T));
  }
  const std::string &buffer() const { return buffer_; }

 private:
  std::string buffer_;
};

/// Reads plain values back; every read is bounds-checked and a short buffer
/// throws Error("truncated ...") naming the file.
/// An array inside a buffer, read in place: element i is copied out on
/// access (the buffer need not be aligned for T).
template <typename T>
struct PlainArray {
  const char *data = nullptr;
  size_t count = 0;
  size_t size() const { return count; }
  T operator[](size_t i) const {
    T value;
    std::memcpy(&value, data + i * sizeof(T), sizeof(T));
    return value;
  }
};

class BinaryReader {
 public:
  BinaryReader(const std::string &buffer, std::filesystem::path file)
      : buffer_(buffer), file_(std::move(file)) {}
  /// A bool is one byte, 0 or 1; any other value throws Error (copying it
  /// into a bool would be undefined behaviour).
  template <typename T>
  T Read() {
    static_assert(IsPlainBytes<T>::value, "plain values only");
    if constexpr (std::is_same_v<T, bool>) {
      const uint8_t byte = Read<uint8_t>();
      if (byte > 1)
        throw Error("corrupt file: a boolean stored as " +
                        std::to_string(byte) + " at byte " +
                        std::to_string(offset_ - 1) + " (expected 0 or 1)",
                    file_);
      return byte == 1;
    }
    Require(sizeof(T));
    T value;
    std::memcpy(&value, buffer_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  std::string ReadString() {
    const uint64_t size = Read<uint64_t>();
    Require(size);
    std::string text = buffer_.substr(offset_, size);
    offset_ += size;
    return text;
  }
  template <typename T>
  std::vector<T> ReadVector(uint64_t max_size = 1ull << 32) {
    const uint64_t size = Read<uint64_t>();
    if (size > max_size)
      throw Error("corrupt file: implausible array size", file_);
    Require(size * sizeof(T));
    std::vector<T> values(size);
    if (size)
      std::memcpy(values.data(), buffer_.data() + offset_, size * sizeof(T));
    offset_ += size * sizeof(T);
    return values;
  }
  /// What WriteVector wrote, without copying it out of the buffer (which
  /// must outlive the result).
  template <typename T>
  PlainArray<T> ReadArray(uint64_t max_size = 1ull << 32) {
    static_assert(IsPlainBytes<T>::value, "plain values only");
    const uint64_t size = Read<uint64_t>();
    if (size > max_size)
      throw Error("corrupt file: implausible array size", file_);
    Require(size * sizeof(T));
    PlainArray<T> array{buffer_.data() + offset_, static_cast<size_t>(size)};
    offset_ += size * sizeof(T);
    return array;
  }
  bool AtEnd() const { return offset_ == buffer_.size(); }
  size_t offset() const { return offset_; }

 private:
  void Require(uint64_t size) const {
    if (size > buffer_.size() - offset_)
      throw Error("file is truncated or corrupt (needed " +
                      std::to_string(size) + " more bytes at offset " +
                      std::to_string(offset_) + ")",
                  file_);
  }
  const std::string &buffer_;
  std::filesystem::path file_;
  size_t offset_ = 0;
};

}  // namespace kinetrack

#endif  // KINETRACK_IO_BINARY_FILE_H_
