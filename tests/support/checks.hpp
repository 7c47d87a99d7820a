// Catch2 checks the test files share (one definition for a unity build of a test area; see
// support/numbers.hpp).
#pragma once

#include <string>

#include "support/catch.hpp"

namespace forcesense::test {

/// Checks that `message` contains `part`, printing both when it does not.
inline void check_contains(const std::string& message, const std::string& part) {
  INFO("message: " << message);
  INFO("expected to contain: " << part);
  CHECK(message.find(part) != std::string::npos);
}

}  // namespace forcesense::test
