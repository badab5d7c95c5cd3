// SPDX-License-Identifier: MIT
// The temporary path a fuzz target writes its input to, the same in every
// run where it can be. libFuzzer learns the strings the code under test
// compares, the path among them: a name with the process id made two runs
// of the same seed explore differently, and `scripts/fuzz --seed` relies on
// them being the same. A second process of the same target at once (the
// lock is taken) falls back to a name with its process id.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace kinetrack_fuzz {

// `<temp>/<stem>` while this process holds `<temp>/<stem>.lock` (until it
// exits), else `<temp>/<stem>_<pid>`. Call once per process.
inline std::filesystem::path StableTempPath(const std::string &stem) {
  const std::filesystem::path directory =
      std::filesystem::temp_directory_path();
  const std::string lock = (directory / (stem + ".lock")).string();
  const int descriptor = ::open(lock.c_str(), O_CREAT | O_RDWR, 0600);
  if (descriptor >= 0 && ::flock(descriptor, LOCK_EX | LOCK_NB) == 0)
    return directory / stem;  // the descriptor stays open: the lock is held
  if (descriptor >= 0) ::close(descriptor);
  return directory / (stem + "_" + std::to_string(::getpid()));
}

}  // namespace kinetrack_fuzz
