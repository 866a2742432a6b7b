#pragma once
// A child process with its standard output read line by line: how the launcher runs the
// bench's processes, and how tests drive them.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace hil::supervisor {

class Subprocess {
 public:
  struct Options {
    std::vector<std::string> env;  // extra NAME=VALUE entries on top of the parent's environment
    bool capture_stdout = true;    // otherwise the child inherits the parent's stdout
    std::string stderr_file;       // empty: inherit the parent's stderr
    bool new_process_group = true; // so a Ctrl-C at the terminal reaches the launcher first
    // Set in the child before exec, so every thread the program starts (the middleware's
    // receive threads too) inherits them. A refusal leaves the child on normal scheduling:
    // ask probe_scheduling() first to know.
    int fifo_priority = 0;         // > 0: SCHED_FIFO at this priority
    std::vector<int> cpus;         // non-empty: the CPUs the child may run on
  };

  // Throws std::runtime_error naming the program if it cannot be started.
  Subprocess(const std::vector<std::string>& argv, const Options& options);
  explicit Subprocess(const std::vector<std::string>& argv) : Subprocess(argv, Options{}) {}
  ~Subprocess();  // kills (SIGKILL) and reaps a child still running
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  // Next line of the child's stdout (without the newline), or nullopt on timeout or EOF.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  // Reads lines until one contains `needle`; returns it, or nullopt on timeout/EOF.
  std::optional<std::string> wait_for_line(const std::string& needle, std::chrono::milliseconds timeout);
  // Everything the child printed so far that has been read (for diagnostics).
  [[nodiscard]] const std::string& transcript() const { return transcript_; }

  void signal(int signo) const;
  // Exit status (code, or 128+signal), or nullopt if still running after the timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  [[nodiscard]] bool running();
  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  bool fill_buffer(std::chrono::milliseconds timeout);
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string name_;
  std::string buffer_;
  std::string transcript_;
  std::optional<int> status_;
  bool eof_ = false;
};

// What this process may ask for its children, tried in a forked child so that nothing here
// changes: SCHED_FIFO at `fifo_priority` (if > 0), mlockall (if `lock_memory`), placement on
// `cpus` (if any). Each is empty when granted (or not asked), else why it was refused.
struct SchedulingProbe {
  std::string fifo, memory_lock, cpus;
};
SchedulingProbe probe_scheduling(int fifo_priority, bool lock_memory, const std::vector<int>& cpus);

}  // namespace hil::supervisor
