// SPDX-License-Identifier: MIT
#include <kinetrack/config/generator.h>

#include <cstdio>

#include "commands.h"

namespace kinetrack::cli {

int RunSchema() {
  for (const ConfigClassSchema &c : ConfigSchema()) {
    std::printf("## %s\n\nmetafile: %s%s\n\n", c.name.c_str(),
                c.metafile.c_str(), c.built ? "" : " (not in this build)");
    if (!c.options_type.empty())
      std::printf("options: %s\n\n", c.options_type.c_str());
    std::printf("| key | where | type | default |\n|---|---|---|---|\n");
    for (const std::string &key : c.entry_keys)
      std::printf("| `%s` | entry | | |\n", key.c_str());
    for (const auto &key : c.metafile_key_details)
      std::printf("| `%s` | metafile%s | %s | %s |\n", key.name.c_str(),
                  key.required ? " (required)" : "", key.type.c_str(),
                  key.default_value.c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace kinetrack::cli
