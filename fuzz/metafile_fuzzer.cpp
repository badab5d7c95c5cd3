// SPDX-License-Identifier: MIT
// libFuzzer target: any bytes as a metafile (YAML through OpenCV's
// FileStorage and kinetrack's checks). Reading every key as each type a
// configuration uses must succeed or throw kinetrack::Error; a crash,
// abort, hang or sanitizer report is a bug.
#include <kinetrack/core/error.h>
#include <kinetrack/io/metafile.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace {
template <typename T>
void TryRead(kinetrack::MetafileReader &reader, const std::string &key) {
  try {
    T value{};
    reader.Optional(key.c_str(), &value);
  } catch (const kinetrack::Error &) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  const std::string text(reinterpret_cast<const char *>(data), size);
  try {
    kinetrack::MetafileReader reader =
        kinetrack::MetafileReader::FromString(text, "/tmp/fuzz.yaml", "fuzz");
    for (const std::string &key : reader.Keys()) {
      TryRead<float>(reader, key);
      TryRead<int>(reader, key);
      TryRead<bool>(reader, key);
      TryRead<std::string>(reader, key);
      TryRead<std::vector<float>>(reader, key);
      TryRead<std::vector<std::string>>(reader, key);
      TryRead<kinetrack::Transform3fA>(reader, key);
      try {
        for (kinetrack::MetafileReader &item : reader.Items(key))
          for (const std::string &inner : item.Keys())
            TryRead<std::string>(item, inner);
      } catch (const kinetrack::Error &) {
      }
    }
  } catch (const kinetrack::Error &) {
  }
  return 0;
}
