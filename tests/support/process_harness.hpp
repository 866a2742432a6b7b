#pragma once
// What the multi-process tests share: the vendors and their pairings, and a bench process whose
// stderr (spdlog) goes to a file that a failing test shows. The plant's, the controller's, the
// planner's and the DDS layer's process tests build on it.

#include "hil/dds/participant.hpp"
#include "hil/supervisor/subprocess.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace hil::test {

using dds::Vendor;

inline std::string vendor_name(Vendor v) { return std::string(dds::to_string(v)); }

// Both vendors, and every writer → reader pairing of them (the same vendor first, then mixed).
inline constexpr std::array<Vendor, 2> kVendors{Vendor::fastdds, Vendor::cyclonedds};
struct VendorPair {
  Vendor writer;
  Vendor reader;
};
inline constexpr std::array<VendorPair, 4> kVendorPairs{{{Vendor::fastdds, Vendor::fastdds},
                                                         {Vendor::cyclonedds, Vendor::cyclonedds},
                                                         {Vendor::fastdds, Vendor::cyclonedds},
                                                         {Vendor::cyclonedds, Vendor::fastdds}}};
inline std::string pair_name(const ::testing::TestParamInfo<VendorPair>& info) {
  return vendor_name(info.param.writer) + "_to_" + vendor_name(info.param.reader);
}

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A process of the bench on its own DDS domain (HIL_DOMAIN_ID too), its stderr in a file of this
// run only.
struct BenchProcess {
  std::string name;
  std::string log_file;
  std::unique_ptr<supervisor::Subprocess> process;

  BenchProcess(const std::string& tag, int domain, std::vector<std::string> argv,
               const std::vector<std::string>& prefix = {}) {
    name = tag;
    // (appended: GCC 12 warns falsely (-Wrestrict) on a chain of + with a literal first)
    log_file = ::testing::TempDir();
    log_file.append("hil_").append(tag).append("_").append(std::to_string(domain)).append(".log");
    std::remove(log_file.c_str());  // the process appends; a log shows this run only
    argv.insert(argv.begin(), prefix.begin(), prefix.end());
    supervisor::Subprocess::Options options;
    options.env = {"HIL_DOMAIN_ID=" + std::to_string(domain)};
    options.stderr_file = log_file;
    process = std::make_unique<supervisor::Subprocess>(argv, options);
  }
  [[nodiscard]] std::string log() const { return read_text_file(log_file); }
};

}  // namespace hil::test
