// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>

namespace kinetrack::testing {

template <typename Function>
::testing::AssertionResult ThrowsErrorContaining(
    Function &&function, std::initializer_list<std::string> fragments) {
  try {
    function();
  } catch (const kinetrack::Error &error) {
    const std::string message = error.what();
    for (const std::string &fragment : fragments) {
      if (message.find(fragment) == std::string::npos)
        return ::testing::AssertionFailure()
               << "message '" << message << "' lacks '" << fragment << "'";
    }
    return ::testing::AssertionSuccess() << message;
  } catch (const std::exception &other) {
    return ::testing::AssertionFailure()
           << "threw a std::exception that is not kinetrack::Error: "
           << other.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

}  // namespace kinetrack::testing
