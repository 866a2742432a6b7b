#pragma once
// Helpers shared by both vendors' conversions between wire.hpp types and generated types.

#include "hil/dds/wire.hpp"

#include <cstring>
#include <string>

namespace hil::dds::detail {

// Bounded IDL strings: a longer value is refused, never silently truncated.
inline bool fits(const std::string& s, std::size_t bound) { return s.size() <= bound; }

template <class Eig>
void assign_from(Eig& out, const double* data, std::size_t n) {
  const auto capacity = static_cast<std::size_t>(Eig::MaxRowsAtCompileTime);
  if (n > capacity) n = capacity;  // cannot happen for well-formed samples: vendors enforce bounds
  out.resize(static_cast<Eigen::Index>(n));
  if (n > 0) std::memcpy(out.data(), data, n * sizeof(double));
}

}  // namespace hil::dds::detail
