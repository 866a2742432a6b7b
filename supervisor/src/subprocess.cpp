#include "hil/supervisor/subprocess.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/mman.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace hil::supervisor {

namespace {
using Clock = std::chrono::steady_clock;

int decode_status(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}
}  // namespace

Subprocess::Subprocess(const std::vector<std::string>& argv, const Options& options) {
  if (argv.empty()) throw std::invalid_argument("Subprocess: empty command line");
  name_ = argv.front();
  int pipe_fds[2] = {-1, -1};
  if (options.capture_stdout && pipe2(pipe_fds, O_CLOEXEC) != 0) {
    throw std::runtime_error("Subprocess: pipe failed for " + name_ + ": " + std::strerror(errno));
  }
  // Everything the child needs is prepared before fork: only async-signal-safe calls after it.
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> env_storage;
  for (char** e = environ; *e != nullptr; ++e) env_storage.emplace_back(*e);
  for (const auto& extra : options.env) {
    const auto eq = extra.find('=');
    const std::string key = extra.substr(0, eq + 1);
    std::erase_if(env_storage, [&](const std::string& s) { return s.rfind(key, 0) == 0; });
    env_storage.push_back(extra);
  }
  std::vector<char*> envp;
  for (auto& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  int stderr_fd = -1;
  if (!options.stderr_file.empty()) {
    stderr_fd = ::open(options.stderr_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (stderr_fd < 0) throw std::runtime_error("Subprocess: cannot open " + options.stderr_file);
  }

  cpu_set_t cpu_set;
  CPU_ZERO(&cpu_set);
  for (const int c : options.cpus) {
    if (c >= 0 && c < CPU_SETSIZE) CPU_SET(static_cast<std::size_t>(c), &cpu_set);
  }
  sched_param fifo{};
  fifo.sched_priority = options.fifo_priority;

  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("Subprocess: fork failed for " + name_ + ": " + std::strerror(errno));
  if (pid_ == 0) {
    if (options.new_process_group) setpgid(0, 0);
    if (options.capture_stdout) dup2(pipe_fds[1], STDOUT_FILENO);
    if (stderr_fd >= 0) dup2(stderr_fd, STDERR_FILENO);
    if (options.fifo_priority > 0) (void)sched_setscheduler(0, SCHED_FIFO, &fifo);
    if (!options.cpus.empty()) (void)sched_setaffinity(0, sizeof cpu_set, &cpu_set);
    execvpe(args[0], args.data(), envp.data());
    const char msg[] = "Subprocess: exec failed\n";
    (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
    _exit(127);
  }
  if (stderr_fd >= 0) ::close(stderr_fd);
  if (options.capture_stdout) {
    ::close(pipe_fds[1]);
    stdout_fd_ = pipe_fds[0];
  }
}

Subprocess::~Subprocess() {
  if (running()) {
    ::kill(pid_, SIGKILL);
    wait(std::chrono::milliseconds(5000));
  }
  if (stdout_fd_ >= 0) ::close(stdout_fd_);
}

bool Subprocess::fill_buffer(std::chrono::milliseconds timeout) {
  if (stdout_fd_ < 0 || eof_) return false;
  pollfd pfd{stdout_fd_, POLLIN, 0};
  const int rc = ::poll(&pfd, 1, static_cast<int>(timeout.count()));
  if (rc <= 0) return false;
  char chunk[4096];
  const ssize_t n = ::read(stdout_fd_, chunk, sizeof chunk);
  if (n <= 0) {
    eof_ = true;
    return false;
  }
  buffer_.append(chunk, static_cast<std::size_t>(n));
  transcript_.append(chunk, static_cast<std::size_t>(n));
  return true;
}

std::optional<std::string> Subprocess::read_line(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return line;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 || eof_) break;
    fill_buffer(left);
  }
  if (eof_ && !buffer_.empty()) {
    std::string line;
    line.swap(buffer_);
    return line;
  }
  return std::nullopt;
}

std::optional<std::string> Subprocess::wait_for_line(const std::string& needle, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto line = read_line(left);
    if (!line) return std::nullopt;
    if (line->find(needle) != std::string::npos) return line;
  }
}

void Subprocess::signal(int signo) const {
  if (pid_ > 0) ::kill(pid_, signo);
}

bool Subprocess::running() {
  if (status_) return false;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    status_ = decode_status(status);
    return false;
  }
  return r == 0;
}

std::optional<int> Subprocess::wait(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (running()) {
    if (Clock::now() >= deadline) return std::nullopt;
    // Keep draining stdout so a chatty child cannot block on a full pipe.
    if (!fill_buffer(std::chrono::milliseconds(5))) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // What it wrote just before exiting is still in the pipe. Bounded: a process it left behind
  // may hold the pipe open.
  while (fill_buffer(std::chrono::milliseconds(50))) {
  }
  return status_;
}

}  // namespace hil::supervisor

namespace hil::supervisor {

SchedulingProbe probe_scheduling(int fifo_priority, bool lock_memory, const std::vector<int>& cpus) {
  // The child reports three errno values (0: granted or not asked) through a pipe.
  int fds[2];
  SchedulingProbe out;
  if (pipe2(fds, O_CLOEXEC) != 0) {
    out.fifo = out.memory_lock = out.cpus = std::string("cannot probe: pipe: ") + std::strerror(errno);
    return out;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int c : cpus) {
    if (c >= 0 && c < CPU_SETSIZE) CPU_SET(static_cast<std::size_t>(c), &set);
  }
  sched_param param{};
  param.sched_priority = fifo_priority;
  const pid_t pid = fork();
  if (pid == 0) {
    int errors[3] = {0, 0, 0};
    if (fifo_priority > 0 && sched_setscheduler(0, SCHED_FIFO, &param) != 0) errors[0] = errno;
    if (lock_memory && mlockall(MCL_CURRENT) != 0) errors[1] = errno;
    if (!cpus.empty() && sched_setaffinity(0, sizeof set, &set) != 0) errors[2] = errno;
    (void)!write(fds[1], errors, sizeof errors);
    _exit(0);
  }
  ::close(fds[1]);
  int errors[3] = {0, 0, 0};
  const bool read_all = pid > 0 && ::read(fds[0], errors, sizeof errors) == static_cast<ssize_t>(sizeof errors);
  ::close(fds[0]);
  if (pid > 0) waitpid(pid, nullptr, 0);
  if (!read_all) {
    out.fifo = out.memory_lock = out.cpus = "cannot probe: the probing child did not report";
    return out;
  }
  if (errors[0] != 0) out.fifo = std::string(std::strerror(errors[0])) + " (needs root, CAP_SYS_NICE or RLIMIT_RTPRIO)";
  if (errors[1] != 0) out.memory_lock = std::string(std::strerror(errors[1])) + " (needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK)";
  if (errors[2] != 0) {
    std::string list;
    for (const int c : cpus) {
      if (!list.empty()) list += ',';
      list += std::to_string(c);
    }
    out.cpus = std::string(std::strerror(errors[2])) + " (CPUs " + list + " are not all online and allowed)";
  }
  return out;
}

}  // namespace hil::supervisor
