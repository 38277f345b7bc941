#pragma once
// Where an installed undertow keeps its parts (cmake/UndertowInstall.cmake),
// found from the running executable so that any install prefix works
// (`cmake --install build --prefix P`, the Debian package's /usr):
//
//   P/bin/                      undertow_launch, undertow, undertow_pipeline, undertow_bpl_emulator
//   P/libexec/undertow/<dir>/   the services (gateway/undertow_gateway, ..., supervisor/undertow_supervisor_truth),
//                               operator/undertow_operator (the CLI's body that bin/undertow runs)
//   P/share/undertow/config/    the source tree's config/ (paths inside are relative to each file)
//   P/share/undertow/deploy/    the deployment profiles (../config/... from there), tether template, PKI helper
//   P/lib/systemd/system/       undertow@.service
//
// A program run from the build tree finds none of them (the functions return
// "") and uses the paths of its build instead.

#include <string>

namespace undertow::dds {

/// `P/libexec/undertow` when the running executable is `P/bin/<exe>` and that
/// directory exists, else "".
std::string installedServicesDir();

/// `P/share/undertow` when the running executable is `P/bin/<exe>` or
/// `P/libexec/undertow/<dir>/<exe>` and that directory exists, else "".
std::string installedDataDir();

}  // namespace undertow::dds
