#include "undertow/dds_runtime/install_layout.hpp"

#include <filesystem>
#include <system_error>

namespace undertow::dds {

namespace {

std::string besideExecutable(const char* relative) {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const auto dir = (exe.parent_path() / relative).lexically_normal();
  return std::filesystem::is_directory(dir, ec) ? dir.string() : "";
}

}  // namespace

std::string installedServicesDir() { return besideExecutable(UNDERTOW_INSTALL_SERVICES_REL); }

std::string installedDataDir() {
  const std::string from_bin = besideExecutable(UNDERTOW_INSTALL_DATA_REL);
  return from_bin.empty() ? besideExecutable(UNDERTOW_INSTALL_DATA_FROM_SERVICE_REL) : from_bin;
}

}  // namespace undertow::dds
