#pragma once
// The real G-code written elsewhere (../shared/programs beside the checkout, as in CI). A clone
// without that folder skips the tests that read it, saying so, instead of failing them.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

// Declares `var` as the path of the shared program `name`, or skips the current test.
#define HIL_SHARED_PROGRAM(var, name)                                                            \
  const std::string var = std::string(HIL_SHARED_PROGRAMS_DIR) + "/" + (name);                  \
  if (!std::filesystem::exists(var)) {                                                          \
    GTEST_SKIP() << var << " is absent: the shared programs are read from ../shared/programs "  \
                           "beside the checkout";                                               \
  }                                                                                             \
  static_assert(true)
