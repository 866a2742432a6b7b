// Fuzz target for the YAML readers: scenario, gains, plant config, ARROW and SPIDER4 parameters.
// The first byte picks the reader (and, for gains, the second the robot and law: the letters are
// in tests/fuzz/CMakeLists.txt); the rest is the file. Contract: every input either parses or
// throws the reader's documented error, whose message names the file (and the line where the
// reader promises it). A yaml-cpp exception that leaks out, any other exception, a crash or a
// hang is a finding.
// Built with libFuzzer (clang -fsanitize=fuzzer) or, without clang, as a replay driver over files.
#include "hil/controller/arrow_pid.hpp"
#include "hil/controller/gains.hpp"
#include "hil/controller/spider4_laws.hpp"
#include "hil/plant/config.hpp"
#include "hil/robots/arrow.hpp"
#include "hil/robots/spider4.hpp"
#include "hil/supervisor/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <unistd.h>

namespace {

namespace fs = std::filesystem;

// The readers that take a path read this file; one per process, so parallel jobs do not share it.
const std::string& input_path() {
  static const std::string path = [] {
    const fs::path dir = fs::temp_directory_path() / ("hil-fuzz-yaml-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    return (dir / "input.yaml").string();
  }();
  return path;
}

void write_input(std::string_view text) {
  std::ofstream out(input_path(), std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

[[noreturn]] void finding(const char* reader, const char* what, const std::string& message) {
  std::fprintf(stderr, "fuzz_yaml: %s reader: %s: %s\n", reader, what, message.c_str());
  std::abort();
}

// The documented error must name the file it was reading, and yaml-cpp's own exceptions (which
// derive from std::runtime_error too) must not escape as if they were the reader's.
template <class Error, class F>
void expect(const char* reader, const std::string& file, F&& parse) {
  try {
    parse();
  } catch (const YAML::Exception& e) {
    finding(reader, "yaml-cpp exception escaped", e.what());
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.rfind(file, 0) != 0) finding(reader, "error does not start with the file name", msg);
  }
  // Anything else propagates: libFuzzer reports an uncaught exception as a crash.
}

struct GainsCase {
  std::string_view robot;
  std::string_view law;
};
constexpr std::array<GainsCase, 7> kGains{{{"arrow", "pid"},
                                           {"arrow", "pidff"},
                                           {"spider4", "pid"},
                                           {"spider4", "pid_ff"},
                                           {"spider4", "rise"},
                                           {"spider4", "rise_ff"},
                                           {"spider4", "rise_ff_ag"}}};

const hil::robots::RobotInfo& info_of(std::string_view robot) {
  // The shipped models, built once: the gains are checked against the robot's actuators.
  static const auto arrow = hil::robots::make_arrow(
      hil::robots::load_arrow_parameters(HIL_PROJECT_ROOT "/robots/arrow/arrow.yaml"), {});
  static const auto spider4 = hil::robots::make_spider4(
      hil::robots::load_spider4_parameters(HIL_PROJECT_ROOT "/robots/spider4/spider4.yaml"), {});
  return robot == "arrow" ? arrow->info() : spider4->info();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2 || size > 8192) return 0;
  const std::uint8_t reader = data[0] % 5;
  const GainsCase gains = kGains[data[1] % kGains.size()];
  const std::string_view text(reinterpret_cast<const char*>(data) + 2, size - 2);
  const std::string& file = input_path();
  switch (reader) {
    case 0:
      write_input(text);
      expect<hil::supervisor::ScenarioError>("scenario", file, [&] { (void)hil::supervisor::load_scenario(file); });
      break;
    case 1: {
      write_input(text);
      const auto& info = info_of(gains.robot);
      expect<hil::controller::GainsError>("gains", file, [&] {
        if (gains.robot == "arrow") {
          (void)hil::controller::load_arrow_pid_gains(file, gains.law, info);
        } else {
          (void)hil::controller::load_spider4_gains(file, gains.law, info);
        }
      });
      break;
    }
    case 2:
      // The plant config has a string entry point; its source name is what the errors must name.
      expect<std::invalid_argument>("plant config", "fuzz-plant.yaml",
                                    [&] { (void)hil::plant::parse_plant_config(std::string(text), "fuzz-plant.yaml"); });
      break;
    case 3:
      write_input(text);
      expect<std::runtime_error>("ARROW parameters", file, [&] { (void)hil::robots::load_arrow_parameters(file); });
      break;
    default:
      write_input(text);
      expect<std::runtime_error>("SPIDER4 parameters", file,
                                 [&] { (void)hil::robots::load_spider4_parameters(file); });
      break;
  }
  return 0;
}
