#pragma once
// FNV-1a-64 digests of what a resume must recognise bit for bit: trial
// requests (a persisted trial result is replayed only for the identical
// request), learned patterns (report.json's pattern digests) and
// configuration fingerprints (a checkpoint is restored only into the same
// configuration).
//
// Doubles are hashed as their IEEE-754 64-bit patterns (little-endian byte
// order), so the digest distinguishes -0.0 from 0.0 and every NaN payload;
// matrices as u64 rows, u64 cols, then the doubles in column-major order;
// strings as u64 length then the bytes. FNV-1a-64: offset basis
// 0xcbf29ce484222325, prime 0x100000001b3, one byte at a time. Not a
// cryptographic hash: it detects accidental mismatches, not forgeries.

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "undertow/gateway/trial.hpp"

namespace undertow::persistence {

class Fnv1a64 {
 public:
  static constexpr std::uint64_t kOffsetBasis = 0xcbf29ce484222325ull;
  static constexpr std::uint64_t kPrime = 0x100000001b3ull;

  Fnv1a64& bytes(const void* data, std::size_t size);
  Fnv1a64& u64(std::uint64_t v);  ///< 8 bytes, little-endian
  Fnv1a64& i64(std::int64_t v) { return u64(static_cast<std::uint64_t>(v)); }
  Fnv1a64& f64(double v);         ///< the 64-bit pattern
  Fnv1a64& str(const std::string& s);
  Fnv1a64& matrix(const Eigen::MatrixXd& m);
  Fnv1a64& vector(const Eigen::VectorXd& v) { return matrix(v); }

  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = kOffsetBasis;
};

/// Digest of every field of a trial request: gateway::trialContentKey, the
/// same key that seeds a simulator's per-trial noise (one digest of a trial's
/// content in the whole project; its byte layout is in trial.hpp).
std::uint64_t digest(const gateway::TrialRequest& request);
/// Digest of one matrix (dimensions and doubles as above).
std::uint64_t digest(const Eigen::MatrixXd& m);

/// 16 lower-case hex digits.
std::string hex64(std::uint64_t v);

}  // namespace undertow::persistence
