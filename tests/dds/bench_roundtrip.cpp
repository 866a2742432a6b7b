// Round-trip benchmark (not a test): a joint state goes out, a torque command answering it
// comes back from a separate process, for every vendor pairing, at a fixed rate and flat out;
// and, as the floor, a raw UDP ping-pong of the same payload size over loopback.
//
//   hil_bench_roundtrip [--count N] [--rate-hz R] [--json FILE] [--pairing PLANT:CONTROLLER]...
//                       [--actuators N] [--paced-only] [--echo-wrapper 'CMD ...'] [--udp-address IP]
//                       [--security DIR]
// --security runs both sides secured (DDS Security, hil security init DIR), as the plant and a
// controller: what authentication, access control and AES-GCM encryption cost a round trip.
// --echo-wrapper starts the answering side through a command (e.g. `ip netns exec HOST env ...`:
// another host's namespace); --udp-address is where that side's UDP floor answers.

#include "hil/dds/participant.hpp"
#include "hil/supervisor/metrics.hpp"
#include "hil/supervisor/subprocess.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <mutex>
#include <thread>
#include <vector>

namespace {

using namespace hil;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// The payload of a joint state: positions and applied commands of each actuator (SPIDER4: 6,
// ARROW: 8); the echo answers with as many forces.
int g_actuators = 6;
std::vector<std::string> g_echo_wrapper;  // words before the echo's own command line
std::string g_udp_address = "127.0.0.1";
std::string g_security_dir;  // empty: unsecured

dds::ParticipantOptions bench_participant(const std::string& name, const char* identity) {
  dds::ParticipantOptions o(dds::default_domain_id(), name);
  if (!g_security_dir.empty()) o.security = dds::security_files(g_security_dir, identity);
  return o;
}

std::vector<std::string> echo_command(std::vector<std::string> own) {
  std::vector<std::string> argv = g_echo_wrapper;
  argv.insert(argv.end(), own.begin(), own.end());
  return argv;
}

dds::LoopTiming bench_timing() {
  dds::LoopTiming t;
  t.period = 400us;
  t.deadline_slack = 10ms;  // the benchmark measures latency; deadlines are not its subject
  t.liveliness_lease = 1s;
  return t;
}

void say(const std::string& s) {
  std::printf("%s\n", s.c_str());
  std::fflush(stdout);
}

// The controller side: answers each joint state from the middleware's callback thread.
int run_echo(dds::Vendor vendor) {
  auto participant = dds::Participant::create(vendor, bench_participant("bench-echo", "controller"));
  auto writer = participant->create_writer(dds::topics::torque_command, dds::profiles::torque_command(bench_timing()));
  std::unique_ptr<dds::Reader<wire::JointState>> reader;
  wire::JointState state;
  wire::TorqueCommand command;
  command.controller_id = "bench-echo";
  command.law = "echo";
  command.forces.setZero(g_actuators);
  std::mutex mutex;
  reader = participant->create_reader(dds::topics::joint_state, dds::profiles::joint_state(bench_timing()), {}, [&] {
    std::lock_guard<std::mutex> lock(mutex);
    if (!reader) return;
    while (reader->take(state)) {
      command.answers_sequence = state.sequence_number;
      writer->write(command);
    }
  });
  say("READY");
  for (;;) ::pause();  // until the benchmark kills us
}

int run_udp_echo(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (::inet_pton(AF_INET, g_udp_address.c_str(), &addr.sin_addr) != 1) return 2;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return 2;
  say("READY");
  char buf[2048];
  for (;;) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(fd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n <= 0) break;
    ::sendto(fd, buf, static_cast<size_t>(n), 0, reinterpret_cast<sockaddr*>(&from), len);
  }
  return 0;
}

struct Stats {
  std::string name;
  std::size_t samples = 0;
  std::size_t lost = 0;
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
};

Stats summarize(std::string name, std::vector<double> us, std::size_t lost) {
  Stats s;
  s.name = std::move(name);
  s.samples = us.size();
  s.lost = lost;
  const supervisor::Percentiles p = supervisor::percentiles(std::move(us));
  s.p50 = p.p50;
  s.p99 = p.p99;
  s.p999 = p.p999;
  s.max = p.max;
  return s;
}

// The plant side of one pairing: N round trips, paced at `rate_hz` (0: flat out).
Stats ping_dds(dds::Vendor plant, dds::Vendor controller, int count, double rate_hz, const std::string& exe) {
  supervisor::Subprocess echo(
      echo_command(g_security_dir.empty()
                       ? std::vector<std::string>{exe, "--echo", std::string(dds::to_string(controller)), "--actuators",
                                                  std::to_string(g_actuators)}
                       : std::vector<std::string>{exe, "--echo", std::string(dds::to_string(controller)), "--actuators",
                                                  std::to_string(g_actuators), "--security", g_security_dir}));
  if (!echo.wait_for_line("READY", 20s)) throw std::runtime_error("echo process did not start");
  auto participant = dds::Participant::create(plant, bench_participant("bench-ping", "plant"));
  auto writer = participant->create_writer(dds::topics::joint_state, dds::profiles::joint_state(bench_timing()));
  std::vector<Clock::time_point> arrival(static_cast<std::size_t>(count));
  std::vector<std::atomic<bool>> arrived(static_cast<std::size_t>(count));
  std::mutex mutex;
  std::condition_variable cv;
  std::unique_ptr<dds::Reader<wire::TorqueCommand>> reader;
  wire::TorqueCommand answer;
  reader = participant->create_reader(
      dds::topics::torque_command, dds::profiles::torque_command(bench_timing()), {}, [&] {
        std::lock_guard<std::mutex> lock(mutex);
        if (!reader) return;
        while (reader->take(answer)) {
          const auto k = static_cast<std::size_t>(answer.answers_sequence);
          if (k < arrival.size()) {
            arrival[k] = Clock::now();
            arrived[k].store(true);
          }
        }
        cv.notify_one();
      });
  // Discovery both ways before timing anything.
  const auto discovery_end = Clock::now() + 20s;
  while ((writer->status().matched_readers < 1 || reader->status().matched_writers < 1) &&
         Clock::now() < discovery_end) {
    std::this_thread::sleep_for(5ms);
  }
  wire::JointState state;
  state.positions.setConstant(g_actuators, 0.1);
  state.applied_command.setConstant(g_actuators, 1.0);
  state.applied_owner = "bench";
  // Warm-up until answers come back (both directions matched), then 200 more; none counted.
  std::atomic<std::uint64_t> warm_answers{0};
  const auto warm_end = Clock::now() + 20s;
  for (int i = 0; warm_answers.load() < 200 && Clock::now() < warm_end; ++i) {
    const auto seq = static_cast<std::uint64_t>(count + i);
    state.sequence_number = seq;
    writer->write(state);
    std::unique_lock<std::mutex> lock(mutex);
    if (cv.wait_for(lock, 5ms, [&] { return answer.answers_sequence == seq; })) ++warm_answers;
  }
  if (warm_answers.load() < 200) throw std::runtime_error("no answers from the echo process");
  std::vector<Clock::time_point> sent(static_cast<std::size_t>(count));
  const auto period = rate_hz > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz))
                                  : Clock::duration::zero();
  auto next = Clock::now();
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (rate_hz > 0) {
      // Paced like the real-time plant: after a stall, re-anchor rather than send a burst.
      next += period;
      if (Clock::now() > next + period) next = Clock::now();
      std::this_thread::sleep_until(next);
    }
    state.sequence_number = static_cast<std::uint64_t>(k);
    sent[i] = Clock::now();
    writer->write(state);
    if (rate_hz <= 0) {
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait_for(lock, 1s, [&] { return arrived[i].load(); });
    }
  }
  std::this_thread::sleep_for(500ms);
  {
    std::lock_guard<std::mutex> lock(mutex);
    reader.reset();
  }
  std::vector<double> us;
  std::size_t lost = 0;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    if (!arrived[i].load()) {
      ++lost;
      continue;
    }
    us.push_back(std::chrono::duration<double, std::micro>(arrival[i] - sent[i]).count());
  }
  const std::string name = std::string(dds::to_string(plant)) + " -> " + std::string(dds::to_string(controller)) +
                           (rate_hz > 0 ? " @" + std::to_string(static_cast<int>(rate_hz)) + " Hz" : " flat out") +
                           (g_security_dir.empty() ? "" : ", secured");
  return summarize(name, std::move(us), lost);
}

Stats ping_udp(int count, double rate_hz, const std::string& exe) {
  const int port = 17000 + static_cast<int>(::getpid() % 1000);
  supervisor::Subprocess echo(
      echo_command({exe, "--udp-echo", std::to_string(port), "--udp-address", g_udp_address}));
  if (!echo.wait_for_line("READY", 10s)) throw std::runtime_error("udp echo did not start");
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  ::inet_pton(AF_INET, g_udp_address.c_str(), &addr.sin_addr);
  timeval tv{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  // Same payload as the DDS joint state sample (serialized size of the message plus RTPS headers
  // aside): 8+8+4+n*8+4+n*8+8+4+5+4 bytes of fields for n actuators.
  std::vector<char> payload(static_cast<std::size_t>(52 + 16 * g_actuators), 'x');
  std::vector<double> us;
  std::size_t lost = 0;
  const auto period = rate_hz > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz))
                                  : Clock::duration::zero();
  auto next = Clock::now();
  char buf[2048];
  for (int k = 0; k < count; ++k) {
    if (rate_hz > 0) {
      next += period;
      if (Clock::now() > next + period) next = Clock::now();
      std::this_thread::sleep_until(next);
    }
    const auto t0 = Clock::now();
    ::sendto(fd, payload.data(), payload.size(), 0, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    if (::recv(fd, buf, sizeof buf, 0) <= 0) {
      ++lost;
      continue;
    }
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  ::close(fd);
  return summarize(std::string("raw UDP to ") + g_udp_address + (rate_hz > 0 ? " @" + std::to_string(static_cast<int>(rate_hz)) + " Hz" : " flat out"),
                   std::move(us), lost);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Round trip joint state -> torque command between two processes, every vendor pairing"};
  int count = 20000;
  double rate_hz = 2500.0;
  std::string json_path;
  std::string echo_vendor;
  int udp_port = 0;
  app.add_option("--count", count, "round trips per pairing and mode")->check(CLI::PositiveNumber);
  app.add_option("--rate-hz", rate_hz, "fixed rate (SPIDER4: 2500)")->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "also write the figures here");
  std::vector<std::string> pairings;
  bool paced_only = false;
  std::string wrapper;
  app.add_option("--pairing", pairings, "PLANT:CONTROLLER vendors (default: all four)")->take_all();
  app.add_option("--actuators", g_actuators, "actuators in the payload (SPIDER4 6, ARROW 8)")->check(CLI::Range(1, 8));
  app.add_flag("--paced-only", paced_only, "only the fixed rate, not flat out");
  app.add_option("--echo-wrapper", wrapper, "command words before the answering side's (e.g. ip netns exec HOST)");
  app.add_option("--udp-address", g_udp_address, "address of the UDP floor's answering side")->capture_default_str();
  app.add_option("--echo", echo_vendor, "internal: run the answering side");
  app.add_option("--udp-echo", udp_port, "internal: run the UDP floor's answering side");
  app.add_option("--security", g_security_dir, "DDS Security folder (hil security init): both sides secured");
  CLI11_PARSE(app, argc, argv);
  std::istringstream words(wrapper);
  for (std::string w; words >> w;) g_echo_wrapper.push_back(w);
  try {
    if (!echo_vendor.empty()) return run_echo(dds::parse_vendor(echo_vendor));
    if (udp_port != 0) return run_udp_echo(udp_port);

    // The binary's own path: a wrapper's process would read /proc/self/exe as its own.
    const std::string exe = std::filesystem::canonical("/proc/self/exe").string();
    std::vector<std::pair<dds::Vendor, dds::Vendor>> pairs;
    for (const auto& p : pairings) {
      const auto colon = p.find(':');
      if (colon == std::string::npos) throw std::invalid_argument("--pairing '" + p + "': expected PLANT:CONTROLLER");
      pairs.emplace_back(dds::parse_vendor(p.substr(0, colon)), dds::parse_vendor(p.substr(colon + 1)));
    }
    const dds::Vendor F = dds::Vendor::fastdds, C = dds::Vendor::cyclonedds;
    if (pairs.empty()) pairs = {{F, F}, {C, C}, {F, C}, {C, F}};
    std::vector<Stats> all;
    std::vector<double> rates{rate_hz};
    if (!paced_only) rates.push_back(0.0);
    for (double rate : rates) {
      all.push_back(ping_udp(count, rate, exe));
      for (auto [plant, controller] : pairs) all.push_back(ping_dds(plant, controller, count, rate, exe));
    }
    std::printf("\n%-34s %8s %6s %9s %9s %9s %9s\n", "pair (plant -> controller)", "samples", "lost", "p50 us",
                "p99 us", "p99.9 us", "max us");
    nlohmann::json out = nlohmann::json::array();
    for (const Stats& s : all) {
      std::printf("%-34s %8zu %6zu %9.1f %9.1f %9.1f %9.1f\n", s.name.c_str(), s.samples, s.lost, s.p50, s.p99, s.p999,
                  s.max);
      out.push_back({{"pair", s.name}, {"samples", s.samples}, {"lost", s.lost}, {"p50_us", s.p50},
                     {"p99_us", s.p99}, {"p999_us", s.p999}, {"max_us", s.max}});
    }
    if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    spdlog::error("bench_roundtrip: {}", e.what());
    return 1;
  }
  return 0;
}
