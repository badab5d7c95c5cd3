// SPDX-License-Identifier: MIT
#include "cli_common.h"

#include <csignal>
#include <memory>
#include <mutex>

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

std::function<bool()> InterruptPollInstallingHandler() {
  auto installed = std::make_shared<std::once_flag>();
  return [installed] {
    std::call_once(*installed, InstallInterruptHandler);
    return InterruptRequested().load();
  };
}

}  // namespace kinetrack::cli
