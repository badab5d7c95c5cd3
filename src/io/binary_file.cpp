// SPDX-License-Identifier: MIT
#include <kinetrack/io/binary_file.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace kinetrack {
namespace fs = std::filesystem;

std::string DescribeFileType(const fs::path &path) {
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  switch (status.type()) {
    case fs::file_type::regular: return "a regular file";
    case fs::file_type::directory: return "a directory";
    case fs::file_type::fifo: return "a FIFO (named pipe)";
    case fs::file_type::socket: return "a socket";
    case fs::file_type::block: return "a block device";
    case fs::file_type::character: return "a character device";
    case fs::file_type::not_found: return "nothing (it does not exist)";
    default: return "a special file";
  }
}

std::string ReadFileToString(const fs::path &path) {
  std::error_code error;
  if (!fs::exists(path, error)) throw Error("file does not exist", path);
  if (fs::is_directory(path, error))
    throw Error("expected a file, found a directory", path);
  // A FIFO, device or socket would block or never end: refused.
  if (!fs::is_regular_file(path, error))
    throw Error("expected a regular file, found " + DescribeFileType(path),
                path);
  std::ifstream stream(path, std::ios::binary);
  if (!stream)
    throw Error("file cannot be opened for reading (permissions?)", path);
  // One buffer of the file's size: model caches are megabytes, and every
  // page touched costs (a stringstream copy touched each byte three times).
  // Only a file whose size is unknown, or that grew meanwhile, takes the
  // stream copy for the rest.
  const uintmax_t size = fs::file_size(path, error);
  std::string content(error ? 0 : static_cast<size_t>(size), '\0');
  stream.read(content.data(), static_cast<std::streamsize>(content.size()));
  content.resize(static_cast<size_t>(stream.gcount()));
  if (!stream.bad() && stream.peek() != std::char_traits<char>::eof()) {
    std::ostringstream rest;
    rest << stream.rdbuf();
    content += rest.str();
  }
  if (stream.bad()) throw Error("error while reading file", path);
  return content;
}

fs::path TemporarySiblingPath(const fs::path &path) {
  static std::atomic<uint64_t> counter{0};
  const auto ticks =
      std::chrono::steady_clock::now().time_since_epoch().count();
  std::ostringstream name;
  name << "." << path.filename().string() << ".tmp-" << ::getpid() << "-"
       << counter++ << "-" << (ticks & 0xffffff);
  return path.parent_path() / name.str();
}

void WriteFileAtomically(const fs::path &path, const std::string &bytes) {
  std::error_code error;
  if (!path.parent_path().empty())
    fs::create_directories(path.parent_path(), error);
  const fs::path temporary = TemporarySiblingPath(path);
  {
    std::FILE *file = std::fopen(temporary.c_str(), "wb");
    if (!file) throw Error("cannot open for writing", temporary);
    const size_t written = std::fwrite(bytes.data(), 1, bytes.size(), file);
    const bool flushed = std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0;
    std::fclose(file);
    if (written != bytes.size() || !flushed) {
      fs::remove(temporary, error);
      throw Error("could not write all bytes (disk full?)", path);
    }
  }
  fs::rename(temporary, path, error);
  if (error) {
    fs::remove(temporary, error);
    throw Error(
        "could not move the written file into place: " + error.message(), path);
  }
}

void Hasher::Add(const void *data, size_t size) {
  const auto *bytes = static_cast<const unsigned char *>(data);
  for (size_t i = 0; i < size; ++i) {
    state_ ^= bytes[i];
    state_ *= 1099511628211ull;
  }
}

}  // namespace kinetrack
