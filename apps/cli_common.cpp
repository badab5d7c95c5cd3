// SPDX-License-Identifier: MIT
#include "cli_common.h"

#include <csignal>

namespace kinetrack::cli {

std::atomic<bool> &InterruptRequested() {
  static std::atomic<bool> requested{false};
  return requested;
}

namespace {
extern "C" void OnSignal(int) { InterruptRequested() = true; }
}  // namespace

void InstallInterruptHandler() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

}  // namespace kinetrack::cli
