#pragma once
// Small helpers shared by the test suites (target undertow_test_support,
// linked by every undertow_add_gtest): the source tree's paths, a temporary
// directory removed with everything in it, and bitwise matrix equality.

#include <stdlib.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace undertow::test {

/// The repository's root (compiled in: UNDERTOW_TEST_SOURCE_DIR), so a test
/// finds config/, deploy/ and docs/ from any working directory.
inline std::string sourceDir() { return UNDERTOW_TEST_SOURCE_DIR; }
/// sourceDir() + "/" + relative, e.g. sourcePath("config/arm/paper_arm.yaml").
inline std::string sourcePath(const std::string& relative) { return sourceDir() + "/" + relative; }

/// mkdtemp("/tmp/<prefix>-XXXXXX"), removed (recursively) on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "undertow-test") {
    std::string pattern = "/tmp/" + prefix + "-XXXXXX";
    const char* made = ::mkdtemp(pattern.data());
    if (made == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = made;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Same sizes and the same bits in every entry (NaN equals a NaN of the same bits).
inline bool sameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0);
}

}  // namespace undertow::test
