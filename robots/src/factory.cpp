#include "hil/robots/arrow.hpp"
#include "hil/robots/robot.hpp"
#include "hil/robots/spider4.hpp"

#include <cstdlib>
#include <stdexcept>

namespace hil::robots {

std::string default_parameter_dir() {
  if (const char* env = std::getenv("HIL_ROBOTS_DIR"); env != nullptr && *env != '\0') return env;
  return HIL_ROBOTS_DIR;
}

std::unique_ptr<Robot> make_robot(std::string_view name, const ParameterMismatch& mismatch,
                                  const std::string& parameter_file) {
  const auto file_for = [&](std::string_view robot) {
    return parameter_file.empty()
               ? default_parameter_dir() + "/" + std::string(robot) + "/" + std::string(robot) + ".yaml"
               : parameter_file;
  };
  if (name == "arrow") return make_arrow(load_arrow_parameters(file_for("arrow")), mismatch);
  if (name == "spider4") return make_spider4(load_spider4_parameters(file_for("spider4")), mismatch);
  throw std::invalid_argument("unknown robot '" + std::string(name) + "': expected 'arrow' or 'spider4'");
}

}  // namespace hil::robots
