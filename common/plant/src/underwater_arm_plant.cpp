#include "undertow/plant/underwater_arm_plant.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "undertow/config/node.hpp"

namespace undertow::plant {
namespace {

struct BuoyantGeom {
  int geom;
  int body;
  double volume;
};

struct AddedMassBody {
  int body;
  double mass;
  std::array<double, 3> inertia;  // added, in the body inertia frame
};

struct CoulombDof {
  int dof;
  double friction;
  double smoothing;
};

// Forces this MuJoCo version lacks, applied from mjcb_passive.
struct PassiveExtras {
  double density = 0.0;
  std::vector<BuoyantGeom> buoyant;
  std::vector<AddedMassBody> added;
  std::vector<CoulombDof> coulomb;
  bool buoyancy_on = true;
  bool added_weight_cancel_on = true;
  bool coulomb_on = true;
};

std::mutex& registryMutex() {
  static std::mutex mutex;
  return mutex;
}

std::vector<std::pair<const mjModel*, const PassiveExtras*>>& registry() {
  static std::vector<std::pair<const mjModel*, const PassiveExtras*>> entries;
  return entries;
}

void passiveCallback(const mjModel* m, mjData* d) {
  std::lock_guard<std::mutex> lock(registryMutex());
  const PassiveExtras* extras = nullptr;
  for (const auto& entry : registry()) {
    if (entry.first == m) {
      extras = entry.second;
      break;
    }
  }
  if (extras == nullptr) return;
  const mjtNum zero[3] = {0.0, 0.0, 0.0};
  if (extras->buoyancy_on) {
    for (const BuoyantGeom& g : extras->buoyant) {
      const double s = -extras->density * g.volume;
      const mjtNum force[3] = {s * m->opt.gravity[0], s * m->opt.gravity[1], s * m->opt.gravity[2]};
      mj_applyFT(m, d, force, zero, d->geom_xpos + 3 * g.geom, g.body, d->qfrc_passive);
    }
  }
  if (extras->added_weight_cancel_on) {
    for (const AddedMassBody& b : extras->added) {
      const double s = -b.mass;
      const mjtNum force[3] = {s * m->opt.gravity[0], s * m->opt.gravity[1], s * m->opt.gravity[2]};
      mj_applyFT(m, d, force, zero, d->xipos + 3 * b.body, b.body, d->qfrc_passive);
    }
  }
  if (extras->coulomb_on) {
    for (const CoulombDof& c : extras->coulomb) {
      d->qfrc_passive[c.dof] -= c.friction * std::tanh(d->qvel[c.dof] / c.smoothing);
    }
  }
}

void registerExtras(const mjModel* m, const PassiveExtras* extras) {
  std::lock_guard<std::mutex> lock(registryMutex());
  if (mjcb_passive != nullptr && mjcb_passive != &passiveCallback) {
    throw std::runtime_error(
        "UnderwaterArmPlant: mjcb_passive is already set by other code; the plant needs it for "
        "buoyancy, added-mass weight cancellation and Coulomb friction");
  }
  mjcb_passive = &passiveCallback;
  registry().emplace_back(m, extras);
}

void unregisterExtras(const mjModel* m) {
  std::lock_guard<std::mutex> lock(registryMutex());
  auto& entries = registry();
  entries.erase(std::remove_if(entries.begin(), entries.end(),
                               [m](const auto& entry) { return entry.first == m; }),
                entries.end());
}

double geomVolume(const mjModel* m, int g, const std::string& where) {
  const mjtNum* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_BOX: return 8.0 * s[0] * s[1] * s[2];
    case mjGEOM_SPHERE: return 4.0 / 3.0 * M_PI * s[0] * s[0] * s[0];
    case mjGEOM_ELLIPSOID: return 4.0 / 3.0 * M_PI * s[0] * s[1] * s[2];
    case mjGEOM_CYLINDER: return M_PI * s[0] * s[0] * 2.0 * s[1];
    case mjGEOM_CAPSULE: return M_PI * s[0] * s[0] * 2.0 * s[1] + 4.0 / 3.0 * M_PI * s[0] * s[0] * s[0];
    default:
      throw std::runtime_error(where + ": geom " + std::to_string(g) +
                               " has fluidshape=ellipsoid but a type without a volume "
                               "formula (use box, sphere, ellipsoid, cylinder or capsule)");
  }
}

std::array<double, 3> geomExtents(const mjModel* m, int g) {
  const mjtNum* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_CYLINDER: return {2 * s[0], 2 * s[0], 2 * s[1]};
    case mjGEOM_CAPSULE: return {2 * s[0], 2 * s[0], 2 * s[1] + 2 * s[0]};
    case mjGEOM_SPHERE: return {2 * s[0], 2 * s[0], 2 * s[0]};
    default: return {2 * s[0], 2 * s[1], 2 * s[2]};
  }
}

void quatToMat(const mjtNum q[4], double r[9]) { mju_quat2Mat(r, q); }

std::string numbers(const double* v, int n) {
  std::ostringstream os;
  os.precision(12);
  for (int i = 0; i < n; ++i) os << (i ? " " : "") << v[i];
  return os.str();
}

// Notes `what` when the MJCF gave a value (not MuJoCo's default) that the YAML replaces by another.
void noteOverride(std::vector<std::string>& out, const std::string& what, const double* mjcf, const double* mujoco_default,
                  const double* yaml, int n, const std::string& yaml_key) {
  bool given = false, differs = false;
  for (int i = 0; i < n; ++i) {
    given = given || mjcf[i] != mujoco_default[i];
    differs = differs || std::abs(mjcf[i] - yaml[i]) > 1e-12 * std::max(1.0, std::abs(yaml[i]));
  }
  if (given && differs) {
    out.push_back(what + ": MJCF " + numbers(mjcf, n) + ", plant YAML " + yaml_key + " " + numbers(yaml, n));
  }
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

}  // namespace

// ---------------------------------------------------------------------------

PlantParameters PlantParameters::fromConfig(const config::Node& n) {
  n.rejectUnknownKeys({"mjcf", "timestep_s", "integrator", "gravity_m_s2", "base_body",
                       "base_position_m", "tip_site", "water", "joints"});
  PlantParameters p;
  p.mjcf_path = n.resolvePath(n.get<std::string>("mjcf"));
  p.timestep = n.getPositive("timestep_s");
  p.integrator = n.getEnum("integrator", {"RK4", "Euler", "implicit"});
  const auto g = n.getVector("gravity_m_s2", 3);
  p.gravity = Eigen::Vector3d(g[0], g[1], g[2]);
  p.base_body = n.get<std::string>("base_body");
  const auto b = n.getVector("base_position_m", 3);
  p.base_position = Eigen::Vector3d(b[0], b[1], b[2]);
  p.tip_site = n.get<std::string>("tip_site");

  const config::Node w = n.child("water");
  w.rejectUnknownKeys({"density_kg_m3", "viscosity_Pa_s", "fluidcoef", "buoyancy",
                       "added_mass_coefficient"});
  p.water_density = w.getPositive("density_kg_m3", true);
  p.water_viscosity = w.getPositive("viscosity_Pa_s", true);
  const auto fc = w.getVector("fluidcoef", 5);
  for (int i = 0; i < 5; ++i) {
    if (fc[static_cast<std::size_t>(i)] < 0.0) w.fail("fluidcoef", "five coefficients >= 0");
    p.fluidcoef[i] = fc[static_cast<std::size_t>(i)];
  }
  p.buoyancy = w.get<bool>("buoyancy");
  p.added_mass_coefficient = w.getPositive("added_mass_coefficient", true);

  const config::Node js = n.child("joints");
  if (!js.isSequence() || js.size() == 0) n.fail("joints", "a non-empty sequence, one entry per joint");
  for (std::size_t i = 0; i < js.size(); ++i) {
    const config::Node j = js.at(i);
    j.rejectUnknownKeys({"name", "current_to_torque_Nm_per_A", "gear_ratio", "rotor_inertia_kg_m2",
                         "viscous_damping_Nm_s_per_rad", "coulomb_friction_Nm",
                         "coulomb_smoothing_rad_s", "current_limit_A"});
    JointDrive d;
    d.name = j.get<std::string>("name");
    d.current_to_torque = j.getPositive("current_to_torque_Nm_per_A");
    d.gear_ratio = j.getPositive("gear_ratio");
    d.rotor_inertia = j.getPositive("rotor_inertia_kg_m2", true);
    d.viscous_damping = j.getPositive("viscous_damping_Nm_s_per_rad", true);
    d.coulomb_friction = j.getPositive("coulomb_friction_Nm", true);
    d.coulomb_smoothing = j.getPositive("coulomb_smoothing_rad_s");
    d.current_limit = j.has("current_limit_A") ? j.getPositive("current_limit_A") : 0.0;
    p.joints.push_back(d);
  }
  return p;
}

// ---------------------------------------------------------------------------

struct UnderwaterArmPlant::Impl {
  PlantParameters params;
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  std::unique_ptr<mjModel, ModelDeleter> truth_model;
  std::unique_ptr<mjData, DataDeleter> truth_data;
  PassiveExtras extras;
  PassiveExtras truth_extras;
  std::vector<int> qpos_adr;
  std::vector<int> dof_adr;
  std::vector<double> rigid_mass;
  std::vector<double> rigid_inertia;
  Eigen::VectorXd current_to_torque;
  PlantState state;
  int tip_site = -1;
  InverseDynamicsTerms truth_terms;
  bool registered = false;
  std::vector<std::string> overrides;

  ~Impl() {
    if (registered) {
      unregisterExtras(model.get());
      unregisterExtras(truth_model.get());
    }
  }

  void setAddedInertia(mjModel* m, bool on) const {
    for (int b = 0; b < m->nbody; ++b) {
      m->body_mass[b] = rigid_mass[static_cast<std::size_t>(b)];
      for (int k = 0; k < 3; ++k) m->body_inertia[3 * b + k] = rigid_inertia[static_cast<std::size_t>(3 * b + k)];
    }
    if (on) {
      for (const AddedMassBody& a : extras.added) {
        m->body_mass[a.body] += a.mass;
        for (int k = 0; k < 3; ++k) m->body_inertia[3 * a.body + k] += a.inertia[static_cast<std::size_t>(k)];
      }
    }
    for (int b = 0; b < m->nbody; ++b) m->body_subtreemass[b] = m->body_mass[b];
    for (int b = m->nbody - 1; b > 0; --b) m->body_subtreemass[m->body_parentid[b]] += m->body_subtreemass[b];
  }

  void applyTruthTerms(const InverseDynamicsTerms& t) {
    mjModel* m = truth_model.get();
    m->opt.density = t.fluid ? params.water_density : 0.0;
    m->opt.viscosity = t.fluid ? params.water_viscosity : 0.0;
    for (std::size_t i = 0; i < dof_adr.size(); ++i) {
      m->dof_damping[dof_adr[i]] = t.joint_damping ? params.joints[i].viscous_damping : 0.0;
    }
    if (t.added_inertia != truth_terms.added_inertia) setAddedInertia(m, t.added_inertia);
    {
      std::lock_guard<std::mutex> lock(registryMutex());
      truth_extras.buoyancy_on = t.buoyancy && params.buoyancy;
      truth_extras.added_weight_cancel_on = t.added_inertia;
      truth_extras.coulomb_on = t.coulomb;
    }
    truth_terms = t;
  }
};

UnderwaterArmPlant UnderwaterArmPlant::fromConfig(const std::string& yaml_path) {
  const config::Node root = config::Node::loadFile(yaml_path);
  root.rejectUnknownKeys({"plant"});
  return UnderwaterArmPlant(PlantParameters::fromConfig(root.child("plant")));
}

UnderwaterArmPlant::UnderwaterArmPlant(const PlantParameters& parameters) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.params = parameters;
  const std::string where = "MJCF '" + parameters.mjcf_path + "'";
  char error[1000] = "";
  s.model.reset(mj_loadXML(parameters.mjcf_path.c_str(), nullptr, error, sizeof(error)));
  if (!s.model) throw std::runtime_error(where + ": cannot load: " + error);
  mjModel* m = s.model.get();

  const int n = static_cast<int>(parameters.joints.size());
  if (m->nu != n || m->nv != n || m->nq != n || m->njnt != n) {
    throw std::runtime_error(where + ": expected " + std::to_string(n) +
                             " hinge/slide joints each driven by one motor actuator (config lists " +
                             std::to_string(n) + " joints), model has njnt=" + std::to_string(m->njnt) +
                             " nq=" + std::to_string(m->nq) + " nv=" + std::to_string(m->nv) +
                             " nu=" + std::to_string(m->nu));
  }
  s.current_to_torque.resize(n);
  for (int i = 0; i < n; ++i) {
    const JointDrive& jd = parameters.joints[static_cast<std::size_t>(i)];
    const int jid = mj_name2id(m, mjOBJ_JOINT, jd.name.c_str());
    if (jid < 0) throw std::runtime_error(where + ": no joint named '" + jd.name + "' (config joints[" + std::to_string(i) + "])");
    if (m->jnt_type[jid] != mjJNT_HINGE && m->jnt_type[jid] != mjJNT_SLIDE) {
      throw std::runtime_error(where + ": joint '" + jd.name + "' is not a hinge or slide joint");
    }
    if (m->actuator_trntype[i] != mjTRN_JOINT || m->actuator_trnid[2 * i] != jid) {
      throw std::runtime_error(where + ": actuator " + std::to_string(i) +
                               " must be a joint motor on joint '" + jd.name + "' (actuators in config joint order)");
    }
    const int dof = m->jnt_dofadr[jid];
    s.qpos_adr.push_back(m->jnt_qposadr[jid]);
    s.dof_adr.push_back(dof);
    // Current in, torque out: gear = current_to_torque, no gain/bias dynamics, no hidden clamping.
    const double one = 1.0;
    noteOverride(s.overrides, "actuator " + std::to_string(i) + " gear", &m->actuator_gear[6 * i], &one,
                 &jd.current_to_torque, 1, "current_to_torque_Nm_per_A");
    m->actuator_gear[6 * i] = jd.current_to_torque;
    for (int k = 1; k < 6; ++k) m->actuator_gear[6 * i + k] = 0.0;
    m->actuator_ctrllimited[i] = 0;
    m->actuator_forcelimited[i] = 0;
    m->actuator_dyntype[i] = mjDYN_NONE;
    m->actuator_gaintype[i] = mjGAIN_FIXED;
    m->actuator_biastype[i] = mjBIAS_NONE;
    m->actuator_gainprm[mjNGAIN * i] = 1.0;
    const std::string jname = "joint '" + jd.name + "'";
    const double zero = 0.0, armature = jd.rotor_inertia * jd.gear_ratio * jd.gear_ratio;
    noteOverride(s.overrides, jname + " damping", &m->dof_damping[dof], &zero, &jd.viscous_damping, 1,
                 "viscous_damping_Nm_s_per_rad");
    noteOverride(s.overrides, jname + " armature", &m->dof_armature[dof], &zero, &armature, 1,
                 "rotor_inertia_kg_m2 x gear_ratio^2");
    noteOverride(s.overrides, jname + " frictionloss", &m->dof_frictionloss[dof], &zero, &zero, 1,
                 "(smooth Coulomb friction instead) coulomb_friction_Nm, frictionloss");
    noteOverride(s.overrides, jname + " stiffness", &m->jnt_stiffness[jid], &zero, &zero, 1, "(no springs)");
    m->dof_damping[dof] = jd.viscous_damping;
    m->dof_armature[dof] = jd.rotor_inertia * jd.gear_ratio * jd.gear_ratio;
    m->dof_frictionloss[dof] = 0.0;
    m->jnt_stiffness[jid] = 0.0;
    s.current_to_torque[i] = jd.current_to_torque;
    s.extras.coulomb.push_back({dof, jd.coulomb_friction, jd.coulomb_smoothing});
  }

  const int base = mj_name2id(m, mjOBJ_BODY, parameters.base_body.c_str());
  if (base < 0) throw std::runtime_error(where + ": no body named '" + parameters.base_body + "' (config plant.base_body)");
  {
    const Eigen::Vector3d mjcf_base(m->body_pos[3 * base], m->body_pos[3 * base + 1], m->body_pos[3 * base + 2]);
    if ((mjcf_base - parameters.base_position).norm() > 1e-12) {
      s.overrides.push_back("body '" + parameters.base_body + "' pos: MJCF " + numbers(mjcf_base.data(), 3) +
                            ", plant YAML base_position_m " + numbers(parameters.base_position.data(), 3));
    }
  }
  for (int k = 0; k < 3; ++k) m->body_pos[3 * base + k] = parameters.base_position[k];
  s.tip_site = mj_name2id(m, mjOBJ_SITE, parameters.tip_site.c_str());
  if (s.tip_site < 0) throw std::runtime_error(where + ": no site named '" + parameters.tip_site + "' (config plant.tip_site)");

  {
    const double default_timestep = 0.002, default_gravity[3] = {0.0, 0.0, -9.81}, zero = 0.0;
    noteOverride(s.overrides, "option timestep", &m->opt.timestep, &default_timestep, &parameters.timestep, 1, "timestep_s");
    noteOverride(s.overrides, "option gravity", m->opt.gravity, default_gravity, parameters.gravity.data(), 3, "gravity_m_s2");
    noteOverride(s.overrides, "option density", &m->opt.density, &zero, &parameters.water_density, 1, "water.density_kg_m3");
    noteOverride(s.overrides, "option viscosity", &m->opt.viscosity, &zero, &parameters.water_viscosity, 1,
                 "water.viscosity_Pa_s");
    const char* names[] = {"Euler", "RK4", "implicit"};
    const int yaml_integrator = parameters.integrator == "RK4" ? mjINT_RK4 : parameters.integrator == "Euler" ? mjINT_EULER : mjINT_IMPLICIT;
    if (m->opt.integrator != mjINT_EULER && m->opt.integrator != yaml_integrator) {
      s.overrides.push_back(std::string("option integrator: MJCF ") + names[m->opt.integrator] + ", plant YAML integrator " +
                            parameters.integrator);
    }
  }
  if (parameters.integrator == "RK4") m->opt.integrator = mjINT_RK4;
  else if (parameters.integrator == "Euler") m->opt.integrator = mjINT_EULER;
  else m->opt.integrator = mjINT_IMPLICIT;
  m->opt.timestep = parameters.timestep;
  for (int k = 0; k < 3; ++k) m->opt.gravity[k] = parameters.gravity[k];
  m->opt.density = parameters.water_density;
  m->opt.viscosity = parameters.water_viscosity;

  s.rigid_mass.assign(m->body_mass, m->body_mass + m->nbody);
  s.rigid_inertia.assign(m->body_inertia, m->body_inertia + 3 * m->nbody);
  s.extras.density = parameters.water_density;
  s.extras.buoyancy_on = parameters.buoyancy;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_fluid[mjNFLUID * g] <= 0.0) continue;  // not an ellipsoid-fluid geom
    {
      const double default_coef[5] = {0.5, 0.25, 1.5, 1.0, 1.0};
      const char* gname = mj_id2name(m, mjOBJ_GEOM, g);
      noteOverride(s.overrides, "geom '" + std::string(gname ? gname : std::to_string(g)) + "' fluidcoef",
                   m->geom_fluid + mjNFLUID * g + 1, default_coef, parameters.fluidcoef.data(), 5, "water.fluidcoef");
    }
    for (int k = 0; k < 5; ++k) m->geom_fluid[mjNFLUID * g + 1 + k] = parameters.fluidcoef[k];
    const int body = m->geom_bodyid[g];
    const double volume = geomVolume(m, g, where);
    s.extras.buoyant.push_back({g, body, volume});
    if (parameters.added_mass_coefficient <= 0.0) continue;
    // Added inertia needs the geom centred on the body's centre of mass and its
    // axes aligned (up to a signed permutation) with the body's inertia frame.
    for (int k = 0; k < 3; ++k) {
      if (std::abs(m->geom_pos[3 * g + k] - m->body_ipos[3 * body + k]) > 1e-9) {
        throw std::runtime_error(where + ": geom " + std::to_string(g) +
                                 " is not centred on its body's centre of mass; added inertia needs that");
      }
    }
    double rg[9], ri[9];
    quatToMat(m->geom_quat + 4 * g, rg);
    quatToMat(m->body_iquat + 4 * body, ri);
    const Eigen::Matrix3d Rg = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rg);
    const Eigen::Matrix3d Ri = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(ri);
    const Eigen::Matrix3d R = Ri.transpose() * Rg;  // geom axes in the inertia frame
    const double ma = parameters.added_mass_coefficient * parameters.water_density * volume;
    const auto ext = geomExtents(m, g);
    const int long_axis = static_cast<int>(std::max_element(ext.begin(), ext.end()) - ext.begin());
    const double L = ext[static_cast<std::size_t>(long_axis)];
    Eigen::Vector3d diag_geom = Eigen::Vector3d::Constant(ma * L * L / 12.0);
    diag_geom[long_axis] = 0.0;
    const Eigen::Matrix3d I = R * diag_geom.asDiagonal() * R.transpose();
    if (std::abs(I(0, 1)) + std::abs(I(0, 2)) + std::abs(I(1, 2)) > 1e-12 * (I.trace() + 1e-30)) {
      throw std::runtime_error(where + ": geom " + std::to_string(g) +
                               " axes are not aligned with its body's inertia frame; added inertia needs that");
    }
    bool merged = false;
    for (AddedMassBody& a : s.extras.added) {
      if (a.body == body) {
        a.mass += ma;
        for (int k = 0; k < 3; ++k) a.inertia[static_cast<std::size_t>(k)] += I(k, k);
        merged = true;
      }
    }
    if (!merged) s.extras.added.push_back({body, ma, {I(0, 0), I(1, 1), I(2, 2)}});
  }
  s.setAddedInertia(m, true);
  s.truth_extras = s.extras;

  s.data.reset(mj_makeData(m));
  s.truth_model.reset(mj_copyModel(nullptr, m));
  s.truth_data.reset(mj_makeData(s.truth_model.get()));
  if (!s.data || !s.truth_model || !s.truth_data) throw std::runtime_error(where + ": MuJoCo allocation failed");
  registerExtras(s.model.get(), &s.extras);
  try {
    registerExtras(s.truth_model.get(), &s.truth_extras);
  } catch (...) {
    unregisterExtras(s.model.get());
    throw;
  }
  s.registered = true;

  s.state.q = Eigen::VectorXd::Zero(n);
  s.state.qd = Eigen::VectorXd::Zero(n);
  reset(s.state.q, s.state.qd);
}

UnderwaterArmPlant::UnderwaterArmPlant(UnderwaterArmPlant&&) noexcept = default;
UnderwaterArmPlant& UnderwaterArmPlant::operator=(UnderwaterArmPlant&&) noexcept = default;
UnderwaterArmPlant::~UnderwaterArmPlant() = default;

int UnderwaterArmPlant::joints() const { return static_cast<int>(impl_->dof_adr.size()); }
double UnderwaterArmPlant::timestep() const { return impl_->model->opt.timestep; }
const PlantParameters& UnderwaterArmPlant::parameters() const { return impl_->params; }
const Eigen::VectorXd& UnderwaterArmPlant::currentToTorque() const { return impl_->current_to_torque; }
const mjModel* UnderwaterArmPlant::model() const { return impl_->model.get(); }
const std::vector<std::string>& UnderwaterArmPlant::overrides() const { return impl_->overrides; }
const mjData* UnderwaterArmPlant::data() const { return impl_->data.get(); }
const PlantState& UnderwaterArmPlant::state() const { return impl_->state; }

void UnderwaterArmPlant::reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  const int n = joints();
  if (q.size() != n || qd.size() != n) {
    throw std::invalid_argument("UnderwaterArmPlant::reset: q and qd need " + std::to_string(n) +
                                " entries, got " + std::to_string(q.size()) + " and " + std::to_string(qd.size()));
  }
  if (!q.allFinite() || !qd.allFinite()) throw std::invalid_argument("UnderwaterArmPlant::reset: non-finite q or qd");
  Impl& s = *impl_;
  mjData* d = s.data.get();
  mj_resetData(s.model.get(), d);
  for (int i = 0; i < n; ++i) {
    d->qpos[s.qpos_adr[static_cast<std::size_t>(i)]] = q[i];
    d->qvel[s.dof_adr[static_cast<std::size_t>(i)]] = qd[i];
  }
  mj_forward(s.model.get(), d);
  s.state.q = q;
  s.state.qd = qd;
  s.state.time = 0.0;
}

void UnderwaterArmPlant::step(const Eigen::VectorXd& current_A) {
  const int n = joints();
  if (current_A.size() != n) {
    throw std::invalid_argument("UnderwaterArmPlant::step: current needs " + std::to_string(n) +
                                " entries, got " + std::to_string(current_A.size()));
  }
  Impl& s = *impl_;
  mjData* d = s.data.get();
  for (int i = 0; i < n; ++i) d->ctrl[i] = current_A[i];
  mj_step(s.model.get(), d);
  for (int i = 0; i < n; ++i) {
    s.state.q[i] = d->qpos[s.qpos_adr[static_cast<std::size_t>(i)]];
    s.state.qd[i] = d->qvel[s.dof_adr[static_cast<std::size_t>(i)]];
  }
  s.state.time = d->time;
}

Eigen::Vector3d UnderwaterArmPlant::tipPosition() const {
  const mjtNum* p = impl_->data->site_xpos + 3 * impl_->tip_site;
  return {p[0], p[1], p[2]};
}

Eigen::Vector3d UnderwaterArmPlant::tipPositionAt(const Eigen::VectorXd& q) const {
  return tipPoseAt(q).translation();
}

Eigen::Isometry3d UnderwaterArmPlant::tipPoseAt(const Eigen::VectorXd& q) const {
  const int n = joints();
  if (q.size() != n) throw std::invalid_argument("UnderwaterArmPlant::tipPoseAt: q needs " + std::to_string(n) + " entries");
  Impl& s = *impl_;
  mjData* d = s.truth_data.get();
  for (int i = 0; i < n; ++i) d->qpos[s.qpos_adr[static_cast<std::size_t>(i)]] = q[i];
  mj_kinematics(s.truth_model.get(), d);
  const mjtNum* p = d->site_xpos + 3 * s.tip_site;
  const mjtNum* r = d->site_xmat + 9 * s.tip_site;  // row-major
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  pose.linear() << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return pose;
}

Eigen::VectorXd UnderwaterArmPlant::inverseDynamicsTorque(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                                          const Eigen::VectorXd& qdd,
                                                          const InverseDynamicsTerms& terms) const {
  const int n = joints();
  if (q.size() != n || qd.size() != n || qdd.size() != n) {
    throw std::invalid_argument("UnderwaterArmPlant::inverseDynamics: q, qd, qdd need " + std::to_string(n) + " entries each");
  }
  Impl& s = *impl_;
  s.applyTruthTerms(terms);
  mjData* d = s.truth_data.get();
  for (int i = 0; i < n; ++i) {
    d->qpos[s.qpos_adr[static_cast<std::size_t>(i)]] = q[i];
    d->qvel[s.dof_adr[static_cast<std::size_t>(i)]] = qd[i];
    d->qacc[s.dof_adr[static_cast<std::size_t>(i)]] = qdd[i];
  }
  mj_inverse(s.truth_model.get(), d);
  Eigen::VectorXd tau(n);
  for (int i = 0; i < n; ++i) tau[i] = d->qfrc_inverse[s.dof_adr[static_cast<std::size_t>(i)]];
  return tau;
}

Eigen::VectorXd UnderwaterArmPlant::inverseDynamicsCurrent(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                                           const Eigen::VectorXd& qdd,
                                                           const InverseDynamicsTerms& terms) const {
  return inverseDynamicsTorque(q, qd, qdd, terms).cwiseQuotient(impl_->current_to_torque);
}

Eigen::VectorXd UnderwaterArmPlant::inverseDynamicsCurrent(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                                           const Eigen::VectorXd& qdd) const {
  return inverseDynamicsCurrent(q, qd, qdd, InverseDynamicsTerms{});
}

Eigen::VectorXd UnderwaterArmPlant::inverseDynamicsCurrentDry(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                                              const Eigen::VectorXd& qdd) const {
  return inverseDynamicsCurrent(q, qd, qdd, InverseDynamicsTerms::dry());
}

}  // namespace undertow::plant
