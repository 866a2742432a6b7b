#pragma once
// A fuzz input read as a stream of values (the libFuzzer targets of tests/fuzz): bytes, doubles of
// any bit pattern (the wire carries doubles as they are: NaN, ±inf, denormals), short strings.
// Past the end every read gives zeros.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace hil::test {

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const { return at_ >= size_; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  double number() {
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(byte()) << (8 * i);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  // Up to 11 bytes of any value.
  std::string text() {
    std::string s;
    for (std::uint8_t n = byte() % 12; n > 0; --n) s.push_back(static_cast<char>(byte()));
    return s;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

}  // namespace hil::test
