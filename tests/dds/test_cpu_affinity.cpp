// Where a process may run (dds/cpu_affinity.hpp): the list's text for known sets, and the
// kernel's own account of this process in /proc/self/status.
#include "hil/dds/cpu_affinity.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace {

TEST(CpuAffinity, ListsRunsAsRanges) {
  EXPECT_EQ(hil::dds::cpu_list_text({0, 1}), "0-1");
  EXPECT_EQ(hil::dds::cpu_list_text({1}), "1");
  EXPECT_EQ(hil::dds::cpu_list_text({0, 2, 3}), "0,2-3");
  EXPECT_EQ(hil::dds::cpu_list_text({0, 1, 2, 5, 7, 8}), "0-2,5,7-8");
  EXPECT_EQ(hil::dds::cpu_list_text({}), "unknown");
}

TEST(CpuAffinity, AgreesWithTheKernelsCpusAllowedList) {
  std::ifstream in("/proc/self/status");
  std::string line, kernel;
  while (std::getline(in, line)) {
    if (line.rfind("Cpus_allowed_list:", 0) == 0) kernel = line.substr(line.find_first_not_of(" \t", 18));
  }
  ASSERT_FALSE(kernel.empty());
  EXPECT_EQ(hil::dds::cpu_list_text(hil::dds::allowed_cpus()), kernel);
}

}  // namespace
