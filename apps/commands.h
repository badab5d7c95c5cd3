// SPDX-License-Identifier: MIT
// The kinetrack subcommands.
#ifndef KINETRACK_APPS_COMMANDS_H_
#define KINETRACK_APPS_COMMANDS_H_

#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack::cli {

struct TrackArguments {
  std::filesystem::path config;
  bool headless = false;
  int frames = -1;
  std::filesystem::path poses;
  std::filesystem::path save_overlays;
};
int RunTrack(const TrackArguments &arguments);

/// Prints every configuration class and key as Markdown.
int RunSchema();

}  // namespace kinetrack::cli

#endif  // KINETRACK_APPS_COMMANDS_H_
