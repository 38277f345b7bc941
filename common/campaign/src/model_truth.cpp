#include "undertow/campaign/model_truth.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "undertow/config/node.hpp"
#include "undertow/persistence/binary_codec.hpp"
#include "undertow/persistence/records.hpp"

extern char** environ;

namespace undertow::campaign {

namespace up = undertow::persistence;

std::string plantConfigOfGateway(const std::string& gateway_yaml) {
  const config::Node gw = config::Node::loadFile(gateway_yaml).child("gateway");
  if (!gw.has("mujoco")) return "";
  const config::Node mj = gw.child("mujoco");
  return mj.resolvePath(mj.get<std::string>("plant_config"));
}

up::Bytes encodeBasePath(const JointPath& base) {
  up::BinaryWriter w;
  w.f64(base.grid.dt);
  w.i32(base.grid.samples);
  w.matrix(base.q);
  w.matrix(base.qd);
  w.matrix(base.qdd);
  return w.take();
}

JointPath decodeBasePath(const up::Bytes& payload) {
  up::BinaryReader r(payload);
  JointPath base;
  base.grid.dt = r.f64("grid.dt");
  base.grid.samples = r.i32("grid.samples");
  base.q = r.matrix("q");
  base.qd = r.matrix("qd");
  base.qdd = r.matrix("qdd");
  r.expectEnd("base path");
  return base;
}

up::Bytes encodeModelTruth(const ModelTruth& truth) {
  up::BinaryWriter w;
  w.str(truth.model_file);
  w.vector(truth.current_to_torque);
  w.vector(truth.coulomb.amplitude_A);
  w.vector(truth.coulomb.smoothing_rad_s);
  const up::Bytes sig = up::encodeDynamicsSignature(truth.signature);
  up::Bytes out = w.take();
  out.insert(out.end(), sig.begin(), sig.end());
  return out;
}

ModelTruth decodeModelTruth(const up::Bytes& payload) {
  up::BinaryReader r(payload);
  ModelTruth truth;
  truth.model_file = r.str("model_file");
  truth.current_to_torque = r.vector("current_to_torque");
  truth.coulomb.amplitude_A = r.vector("coulomb.amplitude_A");
  truth.coulomb.smoothing_rad_s = r.vector("coulomb.smoothing_rad_s");
  const auto offset = static_cast<std::ptrdiff_t>(r.offset());
  truth.signature = up::decodeDynamicsSignature(up::Bytes(payload.begin() + offset, payload.end()));
  return truth;
}

up::Bytes encodeReferences(const std::vector<MotionReference>& references) {
  up::BinaryWriter w;
  w.u32(static_cast<std::uint32_t>(references.size()));
  for (const MotionReference& r : references) {
    w.f64(r.period);
    w.matrix(r.q);
    w.matrix(r.qd);
    w.matrix(r.qdd);
  }
  return w.take();
}

std::vector<MotionReference> decodeReferences(const up::Bytes& payload) {
  up::BinaryReader r(payload);
  std::vector<MotionReference> out(r.u32("references"));
  for (MotionReference& m : out) {
    m.period = r.f64("period");
    m.q = r.matrix("q");
    m.qd = r.matrix("qd");
    m.qdd = r.matrix("qdd");
  }
  r.expectEnd("references");
  return out;
}

up::Bytes encodeCurrents(const std::vector<Eigen::MatrixXd>& currents) {
  up::BinaryWriter w;
  w.u32(static_cast<std::uint32_t>(currents.size()));
  for (const Eigen::MatrixXd& u : currents) w.matrix(u);
  return w.take();
}

std::vector<Eigen::MatrixXd> decodeCurrents(const up::Bytes& payload) {
  up::BinaryReader r(payload);
  std::vector<Eigen::MatrixXd> out(r.u32("currents"));
  for (Eigen::MatrixXd& u : out) u = r.matrix("current");
  r.expectEnd("currents");
  return out;
}

std::string modelTruthHelperPath() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("model truth: cannot read /proc/self/exe: " + ec.message());
  return (self.parent_path() / "undertow_supervisor_truth").string();
}

ModelTruth computeModelTruth(const std::string& helper, const std::string& plant_yaml, const JointPath& base,
                             const std::vector<MotionReference>& references) {
  if (plant_yaml.empty()) throw std::runtime_error("model truth: the gateway simulates no plant (no mujoco section)");
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/undertow-truth-XXXXXX";
  std::vector<char> dir(pattern.begin(), pattern.end());
  dir.push_back('\0');
  if (mkdtemp(dir.data()) == nullptr) {
    throw std::runtime_error("model truth: cannot create " + pattern + ": " + std::strerror(errno));
  }
  const std::string scratch(dir.data());
  struct Cleanup {
    std::string path;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  } cleanup{scratch};

  const up::StateStore store(scratch);
  store.write("base", encodeBasePath(base));
  if (!references.empty()) store.write("references", encodeReferences(references));
  std::vector<std::string> args = {helper, "--plant", plant_yaml, "--dir", scratch};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (const int rc = posix_spawn(&pid, helper.c_str(), nullptr, nullptr, argv.data(), environ); rc != 0) {
    throw std::runtime_error("model truth: cannot start " + helper + ": " + std::strerror(rc));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("model truth: waitpid: " + std::string(std::strerror(errno)));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("model truth: " + helper + " failed (" +
                             (WIFEXITED(status) ? "exit code " + std::to_string(WEXITSTATUS(status))
                                                : "signal " + std::to_string(WTERMSIG(status))) +
                             ")");
  }
  ModelTruth truth = decodeModelTruth(store.readOrThrow("truth"));
  if (!references.empty()) {
    truth.currents = decodeCurrents(store.readOrThrow("currents"));
    if (truth.currents.size() != references.size()) {
      throw std::runtime_error("model truth: " + helper + " returned " + std::to_string(truth.currents.size()) +
                               " currents for " + std::to_string(references.size()) + " references");
    }
  }
  return truth;
}

}  // namespace undertow::campaign
