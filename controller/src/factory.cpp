#include "hil/controller/arrow_pid.hpp"
#include "hil/controller/law.hpp"
#include "hil/controller/spider4_laws.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace hil::controller {

std::vector<std::string> law_names(std::string_view robot_name) {
  if (robot_name == "arrow") return {"pid", "pidff"};
  if (robot_name == "spider4") return {"pid", "pid_ff", "rise", "rise_ff", "rise_ff_ag"};
  throw std::invalid_argument("unknown robot '" + std::string(robot_name) + "': expected 'arrow' or 'spider4'");
}

std::string default_gains_dir() {
  if (const char* env = std::getenv("HIL_GAINS_DIR"); env != nullptr && *env != '\0') return env;
  return HIL_CONTROLLER_GAINS_DIR;
}

std::string default_gains_file(std::string_view robot_name, std::string_view law_name) {
  return default_gains_dir() + "/" + std::string(robot_name) + "/" + std::string(law_name) + ".yaml";
}

std::unique_ptr<ControlLaw> make_law(std::string_view robot_name, std::string_view law_name,
                                     const std::string& gains_file, const robots::Robot& nominal) {
  const std::vector<std::string> names = law_names(robot_name);
  if (std::find(names.begin(), names.end(), law_name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown law '" + std::string(law_name) + "' for " + std::string(robot_name) +
                                ": expected one of " + list);
  }
  if (nominal.info().name != robot_name) {
    throw std::invalid_argument("law for '" + std::string(robot_name) + "' given a nominal model of '" +
                                nominal.info().name + "'");
  }
  const std::string file = gains_file.empty() ? default_gains_file(robot_name, law_name) : gains_file;
  if (robot_name == "arrow") {
    return std::make_unique<ArrowPidLaw>(nominal, load_arrow_pid_gains(file, law_name, nominal.info()), file);
  }
  return std::make_unique<Spider4Law>(nominal, load_spider4_gains(file, law_name, nominal.info()),
                                      std::string(law_name), file);
}

}  // namespace hil::controller
