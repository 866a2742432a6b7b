#pragma once
// Loading gain files: controller/gains/<robot>/<law>.yaml. Not real-time safe.

#include <stdexcept>
#include <string>

namespace hil::controller {

// A gains file that cannot be used. what() names the file, the field (and line when known) and
// what was expected.
class GainsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hil::controller
