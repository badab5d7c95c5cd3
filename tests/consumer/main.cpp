// SPDX-License-Identifier: MIT
#include <kinetrack/build_config.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/metafile.h>

#include <iostream>

int main() {
  Eigen::Vector3f w(0.1f, 0.2f, 0.3f);
  const Eigen::Vector3f back = kinetrack::LogSO3<float>(kinetrack::ExpSO3(w));
  const bool ok = (back - w).norm() < 1e-5f &&
                  std::string(kinetrack::Error("r", "f.yaml", "k").what()) ==
                      "f.yaml: key 'k': r";
  std::cout << "kinetrack " << KINETRACK_VERSION
            << (ok ? " consumer ok" : " consumer FAILED") << std::endl;
  return ok ? 0 : 1;
}
