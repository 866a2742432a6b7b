#pragma once
// Where this process may run, as the kernel says (sched_getaffinity): the launcher places a
// lockstep run's loop with it, and each node names it in its start-up line.

#include <string>
#include <vector>

namespace hil::dds {

// The CPUs this process may run on, in order; empty if the kernel does not say.
std::vector<int> allowed_cpus();
// "0-1", "1", "0,2-3" (as /proc/PID/status's Cpus_allowed_list); "unknown" for none.
std::string cpu_list_text(const std::vector<int>& cpus);

}  // namespace hil::dds
