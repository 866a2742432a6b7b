#pragma once
// The runs going on this machine, and the DDS domain each one holds.
//
// Each run of `hil run` holds one domain for its whole life, so runs started side by side never
// meet on the wire: a lock file per domain in runs_folder(), locked with flock(2) by the launcher
// and inherited by every process it starts. The lock goes when the last of them exits, however
// it exits (a SIGKILLed launcher whose children live on still holds its domain). The file holds
// the run's description (JSON), which `hil ps` lists and the tools use to find a run by name or
// by its results folder.

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hil::supervisor {

class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunInfo {
  std::string name;            // the results folder's name: how a user names the run
  std::string run_id;          // unique among runs going on: name and launcher pid
  int domain = -1;
  long pid = 0;                // the launcher's
  std::string scenario;        // file
  std::string out;             // results folder (absolute)
  std::string started;         // local time, ISO 8601
  std::string supervisor_dds;  // the vendor a tool may use to reach the supervisor
  std::string security;        // the run's DDS Security folder; empty: unsecured
  std::vector<int> loop_cpus;  // lockstep: the CPU its plant and first owner are pinned to; empty: none
  int fifo_priority = 0;       // the SCHED_FIFO priority its processes got; 0: normal scheduling
  bool memory_locked = false;  // its plant and controllers lock their memory
};

// HIL_RUNS_DIR, else /tmp/hil-runs (made world-writable, sticky, on first use).
std::string runs_folder();

// Domains a run gets when nothing pins one, in the order they are tried: the bench's default (42)
// first. All are at most 101, so their ports stay below the ephemeral range, and none is a
// domain the test suite pins (tests/CMakeLists.txt).
const std::vector<int>& automatic_domains();

// Holds one domain while it lives (and, through inherited descriptors, while the processes it
// started live).
class DomainLease {
 public:
  // The given domain; throws RunError naming the run that holds it.
  static DomainLease pinned(int domain, RunInfo info);
  // The first free domain of automatic_domains(); throws RunError listing the runs holding them.
  static DomainLease first_free(RunInfo info);

  DomainLease(DomainLease&& other) noexcept;
  DomainLease& operator=(DomainLease&&) = delete;
  DomainLease(const DomainLease&) = delete;
  ~DomainLease();

  [[nodiscard]] const RunInfo& info() const { return info_; }

 private:
  DomainLease(int fd, RunInfo info) : fd_(fd), info_(std::move(info)) {}
  // The lease on that domain, or nothing with the holder's description in *holder.
  static std::optional<DomainLease> try_take(int domain, RunInfo& info, std::optional<RunInfo>* holder);
  int fd_ = -1;
  RunInfo info_;
};

// Held while a launcher chooses its lockstep loop's CPU and takes its domain, so launchers
// started together each see the others' choice (in their leases' descriptions). Not inherited
// by the run's processes. Without the lock file (an unwritable runs folder) it guards nothing.
class PlacementLock {
 public:
  PlacementLock();
  ~PlacementLock();
  PlacementLock(const PlacementLock&) = delete;
  PlacementLock& operator=(const PlacementLock&) = delete;

 private:
  int fd_ = -1;
};

std::string to_json(const RunInfo& info);
// Throws RunError naming the file when the text is not a run description.
RunInfo run_info_from_json(const std::string& text, const std::string& file);

// Every run going on, by domain. A run whose lock is held but whose description is not yet
// written shows with an empty name.
std::vector<RunInfo> running_runs();

// A run going on, found by its results folder (a path with run.json), by its name, or by its
// run id; with an empty argument, the only run going on. Throws RunError saying what is going.
RunInfo find_run(const std::string& name_or_folder);

// The file in a results folder that describes its run.
inline constexpr const char* kRunFile = "run.json";

}  // namespace hil::supervisor
