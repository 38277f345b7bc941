#include "undertow/kinematics/model_file.hpp"

#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <cctype>
#include <cmath>
#include <map>
#include <sstream>
#include <vector>

namespace undertow::kinematics {
namespace {

using Attributes = std::map<std::string, std::string>;

// ------------------------------------------------------------------ MJCF ----

struct MjcfContext {
  std::string file;
  bool degrees = true;          // MuJoCo's default compiler angle
  std::string eulerseq = "xyz";
  bool autolimits = false;
  std::map<std::string, Attributes> joint_defaults;  // class -> attributes (inherited)
  std::map<std::string, Attributes> site_defaults;

  [[noreturn]] void fail(const std::string& element, const std::string& expectation) const {
    throw ModelFileError(file, element, expectation);
  }
};

std::string elementName(const tinyxml2::XMLElement* e) {
  std::string s = std::string("<") + e->Name();
  if (const char* n = e->Attribute("name")) s += std::string(" name=\"") + n + "\"";
  return s + "> (line " + std::to_string(e->GetLineNum()) + ")";
}

std::vector<double> numbers(const MjcfContext& c, const tinyxml2::XMLElement* e, const std::string& key,
                            const std::string& text, std::size_t count) {
  std::istringstream is(text);
  std::vector<double> v;
  double x = 0.0;
  while (is >> x) v.push_back(x);
  if (!is.eof() || v.size() != count) {
    c.fail(elementName(e), "attribute " + key + "=\"" + text + "\" to be " + std::to_string(count) + " numbers");
  }
  for (double d : v) {
    if (!std::isfinite(d)) c.fail(elementName(e), "finite numbers in " + key);
  }
  return v;
}

Eigen::Vector3d vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

Eigen::Quaterniond axisQuat(char axis, double angle) {
  const int k = std::tolower(axis) - 'x';
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(k)));
}

// Pose of a body or site in its parent from pos + one orientation attribute.
Eigen::Isometry3d localPose(const MjcfContext& c, const tinyxml2::XMLElement* e, const Attributes& a) {
  const double unit = c.degrees ? M_PI / 180.0 : 1.0;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (a.count("pos")) t.translation() = vec3(numbers(c, e, "pos", a.at("pos"), 3));
  int given = 0;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (a.count("quat")) {
    ++given;
    const auto v = numbers(c, e, "quat", a.at("quat"), 4);
    q = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
    if (q.norm() < 1e-12) c.fail(elementName(e), "a nonzero quat (w x y z)");
    q.normalize();
  }
  if (a.count("euler")) {
    ++given;
    const auto v = numbers(c, e, "euler", a.at("euler"), 3);
    q = Eigen::Quaterniond::Identity();
    for (std::size_t i = 0; i < 3; ++i) {
      const char ax = c.eulerseq[i];
      const Eigen::Quaterniond r = axisQuat(ax, v[i] * unit);
      q = std::islower(static_cast<unsigned char>(ax)) ? q * r : r * q;
    }
  }
  if (a.count("axisangle")) {
    ++given;
    const auto v = numbers(c, e, "axisangle", a.at("axisangle"), 4);
    const Eigen::Vector3d axis(v[0], v[1], v[2]);
    if (axis.norm() < 1e-12) c.fail(elementName(e), "a nonzero axis in axisangle");
    q = Eigen::Quaterniond(Eigen::AngleAxisd(v[3] * unit, axis.normalized()));
  }
  if (a.count("xyaxes") || a.count("zaxis")) {
    c.fail(elementName(e), "orientation as pos/quat/euler/axisangle (xyaxes and zaxis are not read)");
  }
  if (given > 1) c.fail(elementName(e), "at most one of quat, euler, axisangle");
  t.linear() = q.toRotationMatrix();
  return t;
}

Attributes ownAttributes(const tinyxml2::XMLElement* e) {
  Attributes a;
  for (const tinyxml2::XMLAttribute* x = e->FirstAttribute(); x != nullptr; x = x->Next()) a[x->Name()] = x->Value();
  return a;
}

// Defaults of `class` merged under the element's own attributes.
Attributes withDefaults(const MjcfContext& c, const std::map<std::string, Attributes>& defaults,
                        const tinyxml2::XMLElement* e, const std::string& inherited_class) {
  std::string cls = inherited_class;
  if (const char* k = e->Attribute("class")) cls = k;
  Attributes a;
  const auto it = defaults.find(cls);
  if (it != defaults.end()) {
    a = it->second;
  } else if (cls != "main") {
    c.fail(elementName(e), "class \"" + cls + "\" to be a <default class> of this file");
  }
  for (const auto& [k, v] : ownAttributes(e)) a[k] = v;
  return a;
}

void readDefaults(MjcfContext& c, const tinyxml2::XMLElement* d, const std::string& parent) {
  const char* k = d->Attribute("class");
  const std::string cls = k ? k : (parent.empty() ? "main" : "");
  if (cls.empty()) c.fail(elementName(d), "a class name on a nested <default>");
  Attributes joint = parent.empty() ? Attributes{} : c.joint_defaults[parent];
  Attributes site = parent.empty() ? Attributes{} : c.site_defaults[parent];
  if (const auto* j = d->FirstChildElement("joint")) for (const auto& [n, v] : ownAttributes(j)) joint[n] = v;
  if (const auto* s = d->FirstChildElement("site")) for (const auto& [n, v] : ownAttributes(s)) site[n] = v;
  c.joint_defaults[cls] = joint;
  c.site_defaults[cls] = site;
  for (const auto* sub = d->FirstChildElement("default"); sub; sub = sub->NextSiblingElement("default")) {
    readDefaults(c, sub, cls);
  }
}

const tinyxml2::XMLElement* findSite(const tinyxml2::XMLElement* body, const std::string& name,
                                     std::vector<const tinyxml2::XMLElement*>& path) {
  for (const auto* s = body->FirstChildElement("site"); s; s = s->NextSiblingElement("site")) {
    const char* n = s->Attribute("name");
    if (n && name == n) return s;
  }
  for (const auto* b = body->FirstChildElement("body"); b; b = b->NextSiblingElement("body")) {
    path.push_back(b);
    if (const auto* s = findSite(b, name, path)) return s;
    path.pop_back();
  }
  return nullptr;
}

bool truthy(const std::string& v) { return v == "true"; }

}  // namespace

ModelFileError::ModelFileError(const std::string& file, const std::string& element, const std::string& expectation)
    : std::runtime_error(file + ": " + element + ": expected " + expectation), file_(file), element_(element) {}

SerialChain loadMjcfChain(const std::string& path, const std::string& tip_site) {
  MjcfContext c;
  c.file = path;
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
    c.fail("<file>", std::string("a readable XML file (") + doc.ErrorStr() + ")");
  }
  const auto* root = doc.FirstChildElement("mujoco");
  if (!root) c.fail("<document>", "a <mujoco> root element");
  if (root->FirstChildElement("include")) c.fail(elementName(root->FirstChildElement("include")), "one file, no <include>");
  std::string model_name = root->Attribute("model") ? root->Attribute("model") : path;
  for (const auto* comp = root->FirstChildElement("compiler"); comp; comp = comp->NextSiblingElement("compiler")) {
    if (const char* a = comp->Attribute("angle")) {
      const std::string v = a;
      if (v != "degree" && v != "radian") c.fail(elementName(comp), "angle=\"degree\" or \"radian\"");
      c.degrees = v == "degree";
    }
    if (const char* s = comp->Attribute("eulerseq")) {
      c.eulerseq = s;
      bool ok = c.eulerseq.size() == 3;
      for (char ch : c.eulerseq) ok = ok && std::string("xyzXYZ").find(ch) != std::string::npos;
      if (!ok) c.fail(elementName(comp), "eulerseq of three letters from xyzXYZ");
    }
    if (const char* l = comp->Attribute("autolimits")) c.autolimits = truthy(l);
    if (const char* g = comp->Attribute("coordinate")) {
      if (std::string(g) != "local") c.fail(elementName(comp), "coordinate=\"local\" (global frames are not read)");
    }
  }
  c.joint_defaults["main"] = {};
  c.site_defaults["main"] = {};
  for (const auto* d = root->FirstChildElement("default"); d; d = d->NextSiblingElement("default")) readDefaults(c, d, "");

  const auto* world = root->FirstChildElement("worldbody");
  if (!world) c.fail("<mujoco>", "a <worldbody>");
  std::vector<const tinyxml2::XMLElement*> bodies;
  const auto* site = findSite(world, tip_site, bodies);
  if (!site) c.fail("<worldbody>", "a <site name=\"" + tip_site + "\"> marking the arm's tip");

  const double unit = c.degrees ? M_PI / 180.0 : 1.0;
  std::vector<RevoluteJoint> joints;
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();
  std::string childclass = "main";
  for (const auto* body : bodies) {
    if (const char* cc = body->Attribute("childclass")) childclass = cc;
    pending = pending * localPose(c, body, ownAttributes(body));
    if (body->FirstChildElement("freejoint")) c.fail(elementName(body), "hinge joints only (no <freejoint>)");
    for (const auto* j = body->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      const Attributes a = withDefaults(c, c.joint_defaults, j, childclass);
      const std::string type = a.count("type") ? a.at("type") : "hinge";
      if (type != "hinge") c.fail(elementName(j), "type=\"hinge\" (the chain has revolute joints only)");
      if (a.count("ref") && numbers(c, j, "ref", a.at("ref"), 1)[0] != 0.0) {
        c.fail(elementName(j), "ref=\"0\" (a reference offset is not read)");
      }
      RevoluteJoint rj;
      rj.name = a.count("name") ? a.at("name") : "joint" + std::to_string(joints.size());
      const Eigen::Vector3d anchor = a.count("pos") ? vec3(numbers(c, j, "pos", a.at("pos"), 3)) : Eigen::Vector3d::Zero();
      Eigen::Vector3d axis = a.count("axis") ? vec3(numbers(c, j, "axis", a.at("axis"), 3)) : Eigen::Vector3d::UnitZ();
      if (axis.norm() < 1e-12) c.fail(elementName(j), "a nonzero axis");
      rj.axis = axis.normalized();
      const bool has_range = a.count("range") > 0;
      const std::string limited = a.count("limited") ? a.at("limited") : (c.autolimits ? "auto" : "false");
      if (limited == "true" && !has_range) c.fail(elementName(j), "a range with limited=\"true\"");
      if (has_range && (limited == "true" || (limited == "auto" && c.autolimits))) {
        const auto r = numbers(c, j, "range", a.at("range"), 2);
        if (!(r[0] < r[1])) c.fail(elementName(j), "range with lower < upper");
        rj.lower = r[0] * unit;
        rj.upper = r[1] * unit;
      }
      Eigen::Isometry3d to_anchor = Eigen::Isometry3d::Identity();
      to_anchor.translation() = anchor;
      rj.placement = pending * to_anchor;
      pending = to_anchor.inverse();
      joints.push_back(rj);
    }
  }
  const Attributes sa = withDefaults(c, c.site_defaults, site, childclass);
  const Eigen::Isometry3d tip = pending * localPose(c, site, sa);
  if (joints.empty()) c.fail(elementName(site), "hinge joints between <worldbody> and the tip site");
  return SerialChain(model_name, Eigen::Isometry3d::Identity(), std::move(joints), tip);
}

// ------------------------------------------------------------------ URDF ----

SerialChain loadUrdfChain(const std::string& path, const std::string& tip_link) {
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  if (!model) throw ModelFileError(path, "<robot>", "a URDF that urdfdom can parse");
  urdf::LinkConstSharedPtr link = model->getLink(tip_link);
  if (!link) throw ModelFileError(path, "<robot>", "a <link name=\"" + tip_link + "\"> marking the arm's tip");
  std::vector<urdf::JointConstSharedPtr> up;
  for (; link->parent_joint; link = link->getParent()) up.push_back(link->parent_joint);
  auto pose = [](const urdf::Pose& p) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
    return t;
  };
  std::vector<RevoluteJoint> joints;
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();
  for (auto it = up.rbegin(); it != up.rend(); ++it) {
    const urdf::Joint& j = **it;
    const std::string element = "<joint name=\"" + j.name + "\">";
    pending = pending * pose(j.parent_to_joint_origin_transform);
    if (j.type == urdf::Joint::FIXED) continue;
    if (j.type != urdf::Joint::REVOLUTE && j.type != urdf::Joint::CONTINUOUS) {
      throw ModelFileError(path, element, "type revolute, continuous or fixed");
    }
    RevoluteJoint rj;
    rj.name = j.name;
    const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!axis.allFinite() || axis.norm() < 1e-12) throw ModelFileError(path, element, "a nonzero <axis>");
    rj.axis = axis.normalized();
    if (j.type == urdf::Joint::REVOLUTE) {
      if (!j.limits || !(j.limits->lower < j.limits->upper)) {
        throw ModelFileError(path, element, "<limit lower upper> with lower < upper");
      }
      rj.lower = j.limits->lower;
      rj.upper = j.limits->upper;
    }
    rj.placement = pending;
    pending = Eigen::Isometry3d::Identity();
    joints.push_back(rj);
  }
  if (joints.empty()) throw ModelFileError(path, "<link name=\"" + tip_link + "\">", "revolute joints between the root link and the tip");
  return SerialChain(model->getName(), Eigen::Isometry3d::Identity(), std::move(joints), pending);
}

SerialChain loadArmChain(const std::string& path, const std::string& tip_name) {
  auto endsWith = [&](const std::string& s) {
    return path.size() >= s.size() && path.compare(path.size() - s.size(), s.size(), s) == 0;
  };
  SerialChain chain = endsWith(".urdf")                      ? loadUrdfChain(path, tip_name)
                      : (endsWith(".xml") || endsWith(".mjcf")) ? loadMjcfChain(path, tip_name)
                                                                : throw ModelFileError(path, "<file>", "a .urdf, .xml or .mjcf model file");
  if (chain.joints() < 3 || chain.joints() > 7) {
    throw ModelFileError(path, "<chain to \"" + tip_name + "\">",
                         "3 to 7 revolute joints, found " + std::to_string(chain.joints()));
  }
  return chain;
}

}  // namespace undertow::kinematics
