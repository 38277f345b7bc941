#pragma once
// Helpers shared by the DDS tests: source paths, per-test domain ids,
// /dev/shm accounting.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>
#include "../support/test_support.hpp"
#include "undertow/dds_runtime/runtime.hpp"

namespace undertow::dds::test {

using undertow::test::sourceDir;
inline std::string qosFile() { return sourceDir() + "/config/dds/undertow_qos.xml"; }

/// A test's own participant on `domain` with the project's QoS file.
inline RuntimeOptions clientOptions(int domain, const std::string& service = "test_client") {
  RuntimeOptions o;
  o.service = service;
  o.domain_id = domain;
  o.qos_file = qosFile();
  return o;
}

/// fastrtps_* entries in /dev/shm.
inline std::set<std::string> shmEntries() {
  std::set<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("fastrtps_", 0) == 0 || n.rfind("sem.fastrtps_", 0) == 0) out.insert(n);
  }
  return out;
}

/// The /dev/shm/fastrtps_* files process `pid` has mapped ("self" for this one).
inline std::set<std::string> mappedShm(const std::string& pid = "self") {
  std::set<std::string> out;
  std::ifstream maps("/proc/" + pid + "/maps");
  for (std::string line; std::getline(maps, line);) {
    const auto at = line.find("/dev/shm/fastrtps_");
    if (at != std::string::npos) out.insert(line.substr(at));
  }
  return out;
}

/// Those of `files` that still exist.
inline std::vector<std::string> stillThere(const std::set<std::string>& files) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& f : files) {
    if (std::filesystem::exists(f, ec)) out.push_back(f);
  }
  return out;
}

}  // namespace undertow::dds::test
