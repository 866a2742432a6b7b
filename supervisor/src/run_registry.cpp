#include "hil/supervisor/run_registry.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hil::supervisor {

namespace fs = std::filesystem;

namespace {

std::string lock_path(int domain) { return (fs::path(runs_folder()) / ("domain-" + std::to_string(domain) + ".lock")).string(); }

std::string read_all(int fd) {
  std::string text;
  char buf[4096];
  if (::lseek(fd, 0, SEEK_SET) < 0) return text;
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  return text;
}

// The description in a held lock file, or an unnamed one while its holder has not written it.
RunInfo describe(int fd, int domain, const std::string& file) {
  const std::string text = read_all(fd);
  RunInfo info;
  if (!text.empty()) {
    try {
      info = run_info_from_json(text, file);
    } catch (const RunError&) {
      // being written: shown unnamed
    }
  }
  info.domain = domain;
  return info;
}

std::string holder_text(const RunInfo& r) {
  if (r.name.empty()) return "a run that is starting";
  std::ostringstream os;
  os << "run '" << r.name << "' (launcher pid " << r.pid << ", started " << r.started << ", results in " << r.out
     << ")";
  return os.str();
}

}  // namespace

std::string runs_folder() {
  if (const char* d = std::getenv("HIL_RUNS_DIR"); d != nullptr && *d != '\0') return d;
  return "/tmp/hil-runs";
}

const std::vector<int>& automatic_domains() {
  static const std::vector<int> domains{42, 43, 44, 45, 46, 47, 48, 49, 38, 39, 40, 41};
  return domains;
}

std::string to_json(const RunInfo& r) {
  nlohmann::json j{{"name", r.name},     {"run_id", r.run_id}, {"domain", r.domain},   {"pid", r.pid},
                   {"scenario", r.scenario}, {"out", r.out},   {"started", r.started}, {"supervisor_dds", r.supervisor_dds},
                   {"security", r.security}, {"loop_cpus", r.loop_cpus}, {"fifo_priority", r.fifo_priority},
                   {"memory_locked", r.memory_locked}};
  return j.dump(2) + "\n";
}

RunInfo run_info_from_json(const std::string& text, const std::string& file) {
  try {
    const auto j = nlohmann::json::parse(text);
    RunInfo r;
    r.name = j.at("name").get<std::string>();
    r.run_id = j.at("run_id").get<std::string>();
    r.domain = j.at("domain").get<int>();
    r.pid = j.at("pid").get<long>();
    r.scenario = j.value("scenario", "");
    r.out = j.value("out", "");
    r.started = j.value("started", "");
    r.supervisor_dds = j.value("supervisor_dds", "fastdds");
    r.security = j.value("security", "");
    r.loop_cpus = j.value("loop_cpus", std::vector<int>{});
    r.fifo_priority = j.value("fifo_priority", 0);
    r.memory_locked = j.value("memory_locked", false);
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw RunError(file + ": not a run description (" + e.what() + ")");
  }
}

namespace {
// The runs folder, made writable for every user's launcher (sticky, as /tmp) when this makes it.
std::error_code make_runs_folder(const std::string& folder) {
  std::error_code ec;
  if (fs::create_directories(folder, ec)) ::chmod(folder.c_str(), 01777);
  return ec;
}
}  // namespace

PlacementLock::PlacementLock() {
  const std::string folder = runs_folder();
  (void)make_runs_folder(folder);  // without it, no lock file: placement goes on unguarded
  fd_ = ::open((fs::path(folder) / "placement.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd_ < 0) return;
  ::fchmod(fd_, 0666);  // another user's launcher must be able to take it
  (void)::flock(fd_, LOCK_EX);
}

PlacementLock::~PlacementLock() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<DomainLease> DomainLease::try_take(int domain, RunInfo& info, std::optional<RunInfo>* holder) {
  const std::string folder = runs_folder();
  if (const std::error_code ec = make_runs_folder(folder)) {
    throw RunError("cannot make the runs folder " + folder + ": " + ec.message());
  }
  const std::string path = lock_path(domain);
  // Not O_CLOEXEC: every process of the run inherits the lock and holds the domain while it lives.
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0666);
  if (fd < 0) throw RunError("cannot open " + path + ": " + std::strerror(errno));
  ::fchmod(fd, 0666);  // another user's run must be able to take a free domain
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (holder != nullptr) *holder = describe(fd, domain, path);
    ::close(fd);
    if (err == EWOULDBLOCK) return std::nullopt;
    throw RunError("cannot lock " + path + ": " + std::strerror(err));
  }
  info.domain = domain;
  const std::string text = to_json(info);
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    const int err = errno;
    ::close(fd);
    throw RunError("cannot write " + path + ": " + std::strerror(err));
  }
  return DomainLease(fd, info);
}

DomainLease DomainLease::pinned(int domain, RunInfo info) {
  std::optional<RunInfo> holder;
  if (auto lease = try_take(domain, info, &holder)) return std::move(*lease);
  throw RunError("DDS domain " + std::to_string(domain) + " is in use by " + holder_text(*holder) +
                 "; choose another with --domain, or leave it out to get a free one");
}

DomainLease DomainLease::first_free(RunInfo info) {
  std::string holders;
  for (const int d : automatic_domains()) {
    std::optional<RunInfo> holder;
    if (auto lease = try_take(d, info, &holder)) return std::move(*lease);
    holders += "\n  domain " + std::to_string(d) + ": " + holder_text(*holder);
  }
  throw RunError("every domain a run can be given is in use:" + holders);
}

DomainLease::DomainLease(DomainLease&& other) noexcept : fd_(other.fd_), info_(std::move(other.info_)) {
  other.fd_ = -1;
}

DomainLease::~DomainLease() {
  // The description stays: an unlocked file describes no run, and the next holder rewrites it.
  if (fd_ >= 0) ::close(fd_);
}

std::vector<RunInfo> running_runs() {
  std::vector<RunInfo> runs;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(runs_folder(), ec)) {
    const std::string file = entry.path().filename().string();
    int domain = -1;
    if (std::sscanf(file.c_str(), "domain-%d.lock", &domain) != 1) continue;
    const int fd = ::open(entry.path().c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_SH | LOCK_NB) == 0) {  // nobody holds it: no run there
      ::flock(fd, LOCK_UN);
      ::close(fd);
      continue;
    }
    runs.push_back(describe(fd, domain, entry.path().string()));
    ::close(fd);
  }
  std::sort(runs.begin(), runs.end(), [](const RunInfo& a, const RunInfo& b) { return a.domain < b.domain; });
  return runs;
}

RunInfo find_run(const std::string& name_or_folder) {
  const auto runs = running_runs();
  const auto list = [&] {
    std::string s;
    for (const auto& r : runs) s += "\n  " + (r.name.empty() ? "(starting)" : r.name) + " on domain " + std::to_string(r.domain);
    return s;
  };
  if (name_or_folder.empty()) {
    if (runs.size() == 1) return runs.front();
    if (runs.empty()) throw RunError("no HIL run is going on this machine (hil ps lists them)");
    throw RunError(std::to_string(runs.size()) + " runs are going; say which with --run NAME or --run FOLDER:" + list());
  }
  // A results folder: its run.json names the run.
  const fs::path as_folder = fs::path(name_or_folder) / kRunFile;
  if (fs::exists(as_folder)) {
    std::ifstream in(as_folder);
    std::stringstream text;
    text << in.rdbuf();
    const RunInfo described = run_info_from_json(text.str(), as_folder.string());
    for (const auto& r : runs) {
      if (r.run_id == described.run_id && r.domain == described.domain) return r;
    }
    throw RunError("the run of " + name_or_folder + " (" + described.name + ", domain " +
                   std::to_string(described.domain) + ") is not going any more");
  }
  std::vector<RunInfo> named;
  for (const auto& r : runs) {
    if (r.name == name_or_folder || r.run_id == name_or_folder) named.push_back(r);
  }
  if (named.size() == 1) return named.front();
  if (named.empty()) {
    throw RunError("no run named '" + name_or_folder + "' is going" +
                   (runs.empty() ? std::string(" (no run is going)") : ("; the runs going:" + list())));
  }
  std::string ids;
  for (const auto& r : named) ids += "\n  " + r.run_id + " (domain " + std::to_string(r.domain) + ", " + r.out + ")";
  throw RunError(std::to_string(named.size()) + " runs are named '" + name_or_folder +
                 "'; give the run id or the results folder:" + ids);
}

}  // namespace hil::supervisor
