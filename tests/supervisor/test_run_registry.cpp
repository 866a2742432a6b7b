// The registry of runs going on: each run holds its domain with a lock that lives as long as any
// process of the run, a busy domain is refused naming its holder, and tools find runs by name or
// results folder. Runs in a private folder (HIL_RUNS_DIR), so the real runs of other tests are
// neither seen nor disturbed.

#include "hil/supervisor/run_registry.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace hil::supervisor {
namespace {

namespace fs = std::filesystem;

class RunRegistry : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() / ("hil-runs-test-" + std::to_string(::getpid()));
    fs::remove_all(folder_);
    ::setenv("HIL_RUNS_DIR", folder_.c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("HIL_RUNS_DIR");
    fs::remove_all(folder_);
  }
  static RunInfo run(const std::string& name) {
    RunInfo r;
    r.name = name;
    r.run_id = name + "." + std::to_string(::getpid());
    r.pid = ::getpid();
    r.scenario = "/x/" + name + ".yaml";
    r.out = "/results/" + name;
    r.started = "2026-12-16T06:00:00";
    r.supervisor_dds = "cyclonedds";
    return r;
  }
  fs::path folder_;
};

TEST_F(RunRegistry, RunsGetDistinctDomainsStartingAtTheDefault) {
  auto a = DomainLease::first_free(run("a"));
  auto b = DomainLease::first_free(run("b"));
  EXPECT_EQ(a.info().domain, 42);
  EXPECT_EQ(b.info().domain, 43);
  const auto runs = running_runs();
  ASSERT_EQ(runs.size(), 2U);
  EXPECT_EQ(runs[0].name, "a");
  EXPECT_EQ(runs[0].domain, 42);
  EXPECT_EQ(runs[1].name, "b");
  EXPECT_EQ(runs[1].supervisor_dds, "cyclonedds");
  EXPECT_EQ(runs[1].out, "/results/b");
}

TEST_F(RunRegistry, AReleasedDomainIsFreeAgain) {
  { auto a = DomainLease::first_free(run("a")); }
  EXPECT_TRUE(running_runs().empty());  // the file stays, unlocked: it describes no run
  auto b = DomainLease::first_free(run("b"));
  EXPECT_EQ(b.info().domain, 42);
}

TEST_F(RunRegistry, APinnedDomainInUseIsRefusedNamingItsHolder) {
  auto a = DomainLease::pinned(59, run("first"));
  try {
    auto b = DomainLease::pinned(59, run("second"));
    FAIL() << "domain 59 was given twice";
  } catch (const RunError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("DDS domain 59 is in use by run 'first'"), std::string::npos) << m;
    EXPECT_NE(m.find("/results/first"), std::string::npos) << m;
    EXPECT_NE(m.find("pid " + std::to_string(::getpid())), std::string::npos) << m;
  }
  // A free run does not take a pinned run's domain, nor a pinned one a free run's.
  auto c = DomainLease::first_free(run("c"));
  EXPECT_EQ(c.info().domain, 42);
  EXPECT_THROW(DomainLease::pinned(42, run("d")), RunError);
}

TEST_F(RunRegistry, WhenEveryDomainIsTakenTheRefusalListsTheirHolders) {
  std::vector<DomainLease> held;
  for (std::size_t i = 0; i < automatic_domains().size(); ++i) held.push_back(DomainLease::first_free(run(std::string("r").append(std::to_string(i)))));
  try {
    DomainLease::first_free(run("one-too-many"));
    FAIL() << "a run got a domain when all were taken";
  } catch (const RunError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("domain 42: run 'r0'"), std::string::npos) << m;
    EXPECT_NE(m.find("domain 41: run 'r11'"), std::string::npos) << m;
  }
}

// The lock is inherited: a process the launcher started keeps the domain after the launcher let
// go (a SIGKILLed launcher whose children live on).
TEST_F(RunRegistry, AChildOfTheRunHoldsTheDomainAfterTheLauncherLetsGo) {
  int to_child[2];
  ASSERT_EQ(::pipe(to_child), 0);
  pid_t child = -1;
  {
    auto a = DomainLease::first_free(run("a"));
    child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      char c;
      ::close(to_child[1]);
      (void)::read(to_child[0], &c, 1);  // until the parent says go
      ::_exit(0);
    }
    ::close(to_child[0]);
  }
  const auto runs = running_runs();
  ASSERT_EQ(runs.size(), 1U);
  EXPECT_EQ(runs[0].name, "a");
  EXPECT_THROW(DomainLease::pinned(42, run("b")), RunError);
  ::close(to_child[1]);  // the child leaves
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(running_runs().empty());
  EXPECT_NO_THROW(DomainLease::pinned(42, run("b")));
}

TEST_F(RunRegistry, ToolsFindARunByNameFolderOrAsTheOnlyOne) {
  EXPECT_THROW(find_run(""), RunError);
  auto a = DomainLease::first_free(run("alpha"));
  EXPECT_EQ(find_run("").name, "alpha");  // the only run going
  auto b = DomainLease::first_free(run("beta"));
  try {
    find_run("");
    FAIL() << "two runs going, and no name given";
  } catch (const RunError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("2 runs are going"), std::string::npos) << m;
    EXPECT_NE(m.find("alpha on domain 42"), std::string::npos) << m;
    EXPECT_NE(m.find("beta on domain 43"), std::string::npos) << m;
  }
  EXPECT_EQ(find_run("beta").domain, 43);
  EXPECT_EQ(find_run(b.info().run_id).domain, 43);
  // By results folder: its run.json, as the launcher writes it.
  const fs::path out = folder_ / "results-alpha";
  fs::create_directories(out);
  std::ofstream(out / kRunFile) << to_json(a.info());
  EXPECT_EQ(find_run(out.string()).domain, 42);
  try {
    find_run("gamma");
    FAIL() << "found a run that is not going";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("no run named 'gamma'"), std::string::npos) << e.what();
  }
}

TEST_F(RunRegistry, AFolderOfARunThatEndedSaysSo) {
  const fs::path out = folder_ / "results-old";
  fs::create_directories(out);
  {
    auto a = DomainLease::first_free(run("old"));
    std::ofstream(out / kRunFile) << to_json(a.info());
  }
  try {
    find_run(out.string());
    FAIL() << "an ended run was found";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("is not going any more"), std::string::npos) << e.what();
  }
  std::ofstream(out / kRunFile) << "{not json";
  EXPECT_THROW(find_run(out.string()), RunError);
}

}  // namespace
}  // namespace hil::supervisor
