#pragma once
// The model-based truth of a campaign report (T*, the plant's exact
// signature), for comparison only, computed in a separate process so that the
// process asking for it does not link MuJoCo.
//
// The supervisor service cannot know the arm's model: it runs on the topside
// and talks to any gateway. When the campaign simulates (its gateway YAML has
// a `mujoco:` section), computeModelTruth() runs the helper executable
// `undertow_supervisor_truth` (services/supervisor/truth_main.cpp, the only
// topside program linked with undertow::plant) with a scratch directory:
//   in : record "base"  = the base path (grid dt, samples; q, q', q'' joints x samples)
//        record "references" (optional) = motion references (period; q, qd, qdd
//        joints x samples in the motion's own time)
//   out: record "truth" = the ground-truth signature (plant/ground_truth.hpp),
//        the model file, current_to_torque per joint [N m/A] and the
//        Coulomb term (amplitude [A], smoothing [rad/s] per joint);
//        record "currents" (when references were given) = the plant's exact
//        current along each reference (plant::groundTruthCurrent) [A]
// both undertow::persistence StateStore records (checksummed; doubles bit for
// bit), so the result is identical to computing it in process.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/campaign/truth_coulomb.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/dynamics_signature.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/persistence/state_store.hpp"

namespace undertow::campaign {

struct ModelTruth {
  DynamicsSignature signature;        ///< f1..f4 [A] of the base path on the plant
  std::string model_file;             ///< the plant's MJCF
  Eigen::VectorXd current_to_torque;  ///< per joint [N m/A]
  TruthCoulomb coulomb;               ///< its Coulomb term (plant::coulombCurrentTerm)
  /// The plant's exact current along each requested reference [A], joints x
  /// samples (empty when none was requested).
  std::vector<Eigen::MatrixXd> currents;
};

/// gateway.mujoco.plant_config of a gateway YAML, resolved against the file;
/// "" when the gateway has no `mujoco:` section (a real arm: no truth).
/// Throws config::ConfigError for an unreadable file.
std::string plantConfigOfGateway(const std::string& gateway_yaml);

/// Runs `helper --plant PLANT_YAML --dir SCRATCH` (posix_spawn, waits) on a
/// fresh scratch directory under $TMPDIR (default /tmp), removed afterwards.
/// Throws std::runtime_error naming the helper and its exit status, or the
/// damaged record.
/// `references`: motion references whose true current the helper also
/// computes (ModelTruth::currents, same order).
ModelTruth computeModelTruth(const std::string& helper, const std::string& plant_yaml, const JointPath& base,
                             const std::vector<MotionReference>& references = {});

/// The helper next to the running executable (/proc/self/exe's directory).
std::string modelTruthHelperPath();

// The records exchanged with the helper (exposed for it and for tests).
persistence::Bytes encodeBasePath(const JointPath& base);
JointPath decodeBasePath(const persistence::Bytes& payload);
persistence::Bytes encodeModelTruth(const ModelTruth& truth);
persistence::Bytes encodeReferences(const std::vector<MotionReference>& references);
std::vector<MotionReference> decodeReferences(const persistence::Bytes& payload);
persistence::Bytes encodeCurrents(const std::vector<Eigen::MatrixXd>& currents);
std::vector<Eigen::MatrixXd> decodeCurrents(const persistence::Bytes& payload);
ModelTruth decodeModelTruth(const persistence::Bytes& payload);

}  // namespace undertow::campaign
