#include "undertow/config/node.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace undertow::config {
namespace {

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a sequence";
  return "a map";
}

std::string message(const std::string& file, const std::string& key, const std::string& expected) {
  std::string m = file;
  if (!key.empty()) m += ": key '" + key + "'";
  m += ": expected " + expected;
  return m;
}

template <typename T>
const char* typeName();
template <>
const char* typeName<double>() { return "a number"; }
template <>
const char* typeName<int>() { return "an integer"; }
template <>
const char* typeName<unsigned>() { return "a non-negative integer"; }
template <>
const char* typeName<long>() { return "an integer"; }
template <>
const char* typeName<bool>() { return "true or false"; }
template <>
const char* typeName<std::string>() { return "a string"; }

template <typename T>
T convert(const YAML::Node& n, const std::string& file, const std::string& key) {
  if (!n.IsScalar()) throw ConfigError(file, key, std::string(typeName<T>()) + ", got " + describe(n));
  try {
    T v = n.as<T>();
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) throw YAML::BadConversion(n.Mark());
    }
    return v;
  } catch (const YAML::Exception&) {
    throw ConfigError(file, key, std::string(typeName<T>()) + ", got " + describe(n));
  }
}

}  // namespace

ConfigError::ConfigError(std::string file, std::string key, std::string expected)
    : std::runtime_error(message(file, key, expected)),
      file_(std::move(file)),
      key_(std::move(key)),
      expected_(std::move(expected)) {}

namespace {
// `overlay` merged onto a copy of `base`: maps key by key (recursively), any
// other value of the overlay replaces the base's.
YAML::Node merged(const YAML::Node& base, const YAML::Node& overlay) {
  if (!base.IsMap() || !overlay.IsMap()) return YAML::Clone(overlay);
  YAML::Node out = YAML::Clone(base);
  for (const auto& entry : overlay) {
    if (!entry.first.IsScalar()) throw YAML::Exception(entry.first.Mark(), "a key that is not a plain name");
    const std::string key = entry.first.as<std::string>();
    out[key] = out[key] ? merged(out[key], entry.second) : YAML::Clone(entry.second);
  }
  return out;
}

YAML::Node loadWithExtends(const std::string& path, int depth) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "a readable YAML file (cannot open it)");
  std::stringstream buf;
  buf << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(buf.str());
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "", "valid YAML (" + std::string(e.what()) + ")");
  }
  if (!root.IsMap()) throw ConfigError(path, "", "a YAML map at the top level, got " + describe(root));
  const YAML::Node ext = root["extends"];
  if (!ext) return root;
  if (!ext.IsScalar() || ext.as<std::string>().empty()) {
    throw ConfigError(path, "extends", "the name of a YAML file in the same directory, got " + describe(ext));
  }
  const std::string name = ext.as<std::string>();
  if (name.find('/') != std::string::npos) {
    throw ConfigError(path, "extends",
                      "a file in the same directory (relative paths of both files must mean the same), got '" +
                          name + "'");
  }
  if (depth >= 8) throw ConfigError(path, "extends", "at most 8 levels of extends (a cycle?), got more");
  const std::string base_path = (std::filesystem::path(path).parent_path() / name).string();
  root.remove("extends");
  return merged(loadWithExtends(base_path, depth + 1), root);
}
}  // namespace

Node Node::loadFile(const std::string& path) { return Node(nullptr, loadWithExtends(path, 0), path, ""); }

Node Node::loadString(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin, "", "valid YAML (" + std::string(e.what()) + ")");
  }
  if (!root.IsMap()) throw ConfigError(origin, "", "a YAML map at the top level, got " + describe(root));
  return Node(nullptr, root, origin, "");
}

Node::Node(std::shared_ptr<const void> doc, const YAML::Node& node, std::string file, std::string path)
    : doc_(std::move(doc)),
      node_(std::make_unique<YAML::Node>(node)),
      file_(std::move(file)),
      path_(std::move(path)) {}

Node::Node(const Node& o)
    : doc_(o.doc_), node_(std::make_unique<YAML::Node>(*o.node_)), file_(o.file_), path_(o.path_) {}

Node& Node::operator=(const Node& o) {
  if (this != &o) {
    doc_ = o.doc_;
    node_ = std::make_unique<YAML::Node>(*o.node_);
    file_ = o.file_;
    path_ = o.path_;
  }
  return *this;
}

Node::~Node() = default;

std::string Node::keyPath(const std::string& key) const {
  if (path_.empty()) return key;
  if (key.empty()) return path_;
  return path_ + "." + key;
}

bool Node::has(const std::string& key) const {
  return node_->IsMap() && (*node_)[key].IsDefined() && !(*node_)[key].IsNull();
}
bool Node::isMap() const { return node_->IsMap(); }
bool Node::isSequence() const { return node_->IsSequence(); }
std::size_t Node::size() const { return node_->size(); }

YAML::Node Node::required(const std::string& key) const {
  if (!node_->IsMap()) throw ConfigError(file_, path_, "a map containing '" + key + "'");
  YAML::Node n = (*node_)[key];
  if (!n.IsDefined() || n.IsNull()) throw ConfigError(file_, keyPath(key), "a value (the key is missing)");
  return n;
}

Node Node::child(const std::string& key) const { return Node(doc_, required(key), file_, keyPath(key)); }

Node Node::at(std::size_t index) const {
  if (!node_->IsSequence() || index >= node_->size()) {
    throw ConfigError(file_, path_, "a sequence with at least " + std::to_string(index + 1) + " elements");
  }
  return Node(doc_, (*node_)[index], file_, path_ + "[" + std::to_string(index) + "]");
}

template <typename T>
T Node::get(const std::string& key) const {
  return convert<T>(required(key), file_, keyPath(key));
}

template <typename T>
T Node::get(const std::string& key, const T& fallback) const {
  if (!has(key)) return fallback;
  return get<T>(key);
}

template <typename T>
T Node::as() const {
  return convert<T>(*node_, file_, path_);
}

double Node::getPositive(const std::string& key, bool allow_zero) const {
  const double v = get<double>(key);
  if (v < 0.0 || (!allow_zero && v == 0.0)) {
    fail(key, std::string(allow_zero ? "a non-negative" : "a positive") + " number, got '" +
                  (*node_)[key].Scalar() + "'");
  }
  return v;
}

std::vector<double> Node::getVector(const std::string& key, std::size_t expected_size) const {
  YAML::Node n = required(key);
  const std::string size_text = expected_size ? std::to_string(expected_size) + " numbers" : "numbers";
  if (!n.IsSequence()) throw ConfigError(file_, keyPath(key), "a sequence of " + size_text + ", got " + describe(n));
  if (expected_size && n.size() != expected_size) {
    throw ConfigError(file_, keyPath(key),
                      "a sequence of " + size_text + ", got " + std::to_string(n.size()) + " elements");
  }
  std::vector<double> out;
  out.reserve(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    out.push_back(convert<double>(n[i], file_, keyPath(key) + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::string Node::getEnum(const std::string& key, std::initializer_list<const char*> allowed) const {
  const auto v = get<std::string>(key);
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += (list.empty() ? "" : ", ") + std::string(a);
  }
  fail(key, "one of {" + list + "}, got '" + v + "'");
}

void Node::rejectUnknownKeys(std::initializer_list<const char*> known) const {
  if (!node_->IsMap()) throw ConfigError(file_, path_, "a map, got " + describe(*node_));
  for (const auto& kv : *node_) {
    if (!kv.first.IsScalar()) throw ConfigError(file_, path_, "plain names as keys, got a " + describe(kv.first) + " key");
    const std::string k = kv.first.as<std::string>();
    bool ok = false;
    std::string list;
    for (const char* a : known) {
      ok = ok || k == a;
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    if (!ok) throw ConfigError(file_, keyPath(k), "no such key; known keys here: " + list);
  }
}

std::string Node::resolvePath(const std::string& relative) const {
  std::filesystem::path p(relative);
  if (p.is_absolute()) return p.string();
  return (std::filesystem::path(file_).parent_path() / p).lexically_normal().string();
}

void Node::fail(const std::string& key, const std::string& expected) const {
  throw ConfigError(file_, keyPath(key), expected);
}

template double Node::get<double>(const std::string&) const;
template int Node::get<int>(const std::string&) const;
template unsigned Node::get<unsigned>(const std::string&) const;
template long Node::get<long>(const std::string&) const;
template bool Node::get<bool>(const std::string&) const;
template std::string Node::get<std::string>(const std::string&) const;
template double Node::get<double>(const std::string&, const double&) const;
template int Node::get<int>(const std::string&, const int&) const;
template unsigned Node::get<unsigned>(const std::string&, const unsigned&) const;
template long Node::get<long>(const std::string&, const long&) const;
template bool Node::get<bool>(const std::string&, const bool&) const;
template std::string Node::get<std::string>(const std::string&, const std::string&) const;
template double Node::as<double>() const;
template int Node::as<int>() const;
template bool Node::as<bool>() const;
template std::string Node::as<std::string>() const;

}  // namespace undertow::config
