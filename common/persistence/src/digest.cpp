#include "undertow/persistence/digest.hpp"

#include <cstring>

namespace undertow::persistence {

Fnv1a64& Fnv1a64::bytes(const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h_ ^= p[i];
    h_ *= kPrime;
  }
  return *this;
}

Fnv1a64& Fnv1a64::u64(std::uint64_t v) {
  std::uint8_t b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
  return bytes(b, sizeof b);
}

Fnv1a64& Fnv1a64::f64(double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  return u64(bits);
}

Fnv1a64& Fnv1a64::str(const std::string& s) {
  u64(s.size());
  return bytes(s.data(), s.size());
}

Fnv1a64& Fnv1a64::matrix(const Eigen::MatrixXd& m) {
  u64(static_cast<std::uint64_t>(m.rows()));
  u64(static_cast<std::uint64_t>(m.cols()));
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) f64(m(i, j));
  return *this;
}

std::uint64_t digest(const gateway::TrialRequest& r) { return gateway::trialContentKey(r); }

std::uint64_t digest(const Eigen::MatrixXd& m) { return Fnv1a64().matrix(m).value(); }

std::string hex64(std::uint64_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i) {
    s[static_cast<std::size_t>(i)] = digits[v & 0xf];
    v >>= 4;
  }
  return s;
}

}  // namespace undertow::persistence
