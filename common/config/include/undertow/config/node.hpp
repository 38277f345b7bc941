#pragma once
// Validated access to YAML configuration files (yaml-cpp underneath).
//
// Every error names the file, the key path inside it (e.g.
// `plant.joints[1].damping`) and what was expected, so that a user can fix a
// config without reading code:
//
//   config/arm/paper_arm.yaml: key 'plant.timestep': expected a positive number, got '-1'
//
// A Node is a cheap value (it shares the parsed document). Required keys throw
// ConfigError when absent; optional keys take a default. rejectUnknownKeys()
// catches typos, which YAML would otherwise ignore silently.

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace undertow::config {

/// A configuration error: file, key path, expectation.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key, std::string expected);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& expected() const { return expected_; }

 private:
  std::string file_;
  std::string key_;
  std::string expected_;
};

class Node {
 public:
  /// Parses a YAML file. Throws ConfigError if it cannot be read or parsed.
  /// A top-level `extends: base.yaml` (a file in the same directory, so that
  /// relative paths mean the same in both) makes the file a variant: the
  /// base is loaded (itself possibly extending another, at most 8 levels) and
  /// this file's keys merged onto it, maps key by key, any other value
  /// replacing the base's; `extends` itself is removed. Errors name the
  /// extending file (whose content is the merged document) and the key.
  static Node loadFile(const std::string& path);
  /// Parses YAML text; `origin` stands for the file name in messages.
  static Node loadString(const std::string& text, const std::string& origin = "<string>");

  Node(const Node&);
  Node& operator=(const Node&);
  ~Node();

  const std::string& file() const { return file_; }
  /// Key path of this node inside its file ("" for the document root).
  const std::string& path() const { return path_; }

  bool has(const std::string& key) const;
  bool isMap() const;
  bool isSequence() const;
  std::size_t size() const;

  /// Required child map entry. Throws if absent.
  Node child(const std::string& key) const;
  /// Element i of a sequence node.
  Node at(std::size_t index) const;

  /// Required scalar. T: double, int, bool, std::string, unsigned, long.
  template <typename T>
  T get(const std::string& key) const;
  /// Optional scalar with a default.
  template <typename T>
  T get(const std::string& key, const T& fallback) const;
  /// This node as a scalar.
  template <typename T>
  T as() const;

  /// Required finite number > 0 (or >= 0 when `allow_zero`).
  double getPositive(const std::string& key, bool allow_zero = false) const;
  /// Required sequence of finite numbers; `expected_size` 0 accepts any size.
  std::vector<double> getVector(const std::string& key, std::size_t expected_size = 0) const;
  /// Required string out of a closed set.
  std::string getEnum(const std::string& key, std::initializer_list<const char*> allowed) const;

  /// Throws ConfigError naming the first key of this map not in `known`.
  void rejectUnknownKeys(std::initializer_list<const char*> known) const;

  /// A path given relative to this node's file resolved against that file's
  /// directory (absolute paths are returned unchanged).
  std::string resolvePath(const std::string& relative) const;

  /// Throws ConfigError for this node's key (for checks done by the caller).
  [[noreturn]] void fail(const std::string& key, const std::string& expected) const;

 private:
  Node(std::shared_ptr<const void> doc, const YAML::Node& node, std::string file, std::string path);
  std::string keyPath(const std::string& key) const;
  YAML::Node required(const std::string& key) const;

  std::shared_ptr<const void> doc_;
  std::unique_ptr<YAML::Node> node_;
  std::string file_;
  std::string path_;
};

}  // namespace undertow::config
