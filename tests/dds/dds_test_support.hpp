#pragma once
// What the multi-process DDS tests share: the probe's path and domains that keep
// concurrently running tests apart.

#include "hil/dds/participant.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "process_harness.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace hil::test {

// vendor_name, kVendorPairs, pair_name: process_harness.hpp
// Each test runs in its own DDS domain so ctest -j cannot mix their traffic.
inline int test_domain(int base, int index) { return base + index; }

inline supervisor::Subprocess start_probe(Vendor vendor, int domain, std::vector<std::string> args) {
  std::vector<std::string> argv{HIL_DDS_PROBE, "--dds", vendor_name(vendor)};
  argv.insert(argv.end(), args.begin(), args.end());
  supervisor::Subprocess::Options options;
  options.env = {"HIL_DOMAIN_ID=" + std::to_string(domain)};
  return supervisor::Subprocess(argv, options);
}

}  // namespace hil::test
