#include "undertow/config/node.hpp"
#include "undertow/config/environment.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <cstdlib>
#include <functional>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/test_support.hpp"

using undertow::config::ConfigError;
using undertow::config::Node;

namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST(Config, ReadsScalarsVectorsAndDefaults) {
  const Node n = Node::loadString("plant:\n  timestep: 0.001\n  joints: 3\n  kp: [1, 2.5, 3]\n  name: arm\n", "a.yaml");
  const Node p = n.child("plant");
  EXPECT_DOUBLE_EQ(p.get<double>("timestep"), 0.001);
  EXPECT_EQ(p.get<int>("joints"), 3);
  EXPECT_EQ(p.get<std::string>("name"), "arm");
  EXPECT_EQ(p.getVector("kp", 3), (std::vector<double>{1, 2.5, 3}));
  EXPECT_EQ(p.get<int>("absent", 7), 7);
  EXPECT_TRUE(p.has("kp"));
  EXPECT_FALSE(p.has("absent"));
}

TEST(Config, ErrorsNameFileKeyAndExpectation) {
  const Node n = Node::loadString("plant:\n  timestep: -1\n  kp: [1, x]\n  mode: fastest\n  joints: 2.5\n", "cfg/a.yaml");
  const Node p = n.child("plant");
  EXPECT_EQ(errorOf([&] { p.getPositive("timestep"); }),
            "cfg/a.yaml: key 'plant.timestep': expected a positive number, got '-1'");
  EXPECT_EQ(errorOf([&] { p.getVector("kp", 3); }),
            "cfg/a.yaml: key 'plant.kp': expected a sequence of 3 numbers, got 2 elements");
  EXPECT_EQ(errorOf([&] { p.getVector("kp"); }), "cfg/a.yaml: key 'plant.kp[1]': expected a number, got 'x'");
  EXPECT_EQ(errorOf([&] { p.get<double>("missing"); }),
            "cfg/a.yaml: key 'plant.missing': expected a value (the key is missing)");
  EXPECT_EQ(errorOf([&] { p.getEnum("mode", {"fast", "realtime"}); }),
            "cfg/a.yaml: key 'plant.mode': expected one of {fast, realtime}, got 'fastest'");
  EXPECT_EQ(errorOf([&] { p.get<int>("joints"); }), "cfg/a.yaml: key 'plant.joints': expected an integer, got '2.5'");
  EXPECT_EQ(errorOf([&] { p.rejectUnknownKeys({"timestep", "kp", "mode"}); }),
            "cfg/a.yaml: key 'plant.joints': expected no such key; known keys here: timestep, kp, mode");
  // a complex (non-scalar) key, found by config_fuzz: a ConfigError, not a yaml-cpp exception
  const Node c = Node::loadString("plant:\n  ? [k]\n  : 1\n", "cfg/b.yaml");
  EXPECT_NE(errorOf([&] { c.child("plant").rejectUnknownKeys({"timestep"}); }).find("plain names as keys"),
            std::string::npos);
}

TEST(Config, BadFilesAreReported) {
  EXPECT_NE(errorOf([] { Node::loadFile("/nonexistent/x.yaml"); }).find("/nonexistent/x.yaml: expected a readable"),
            std::string::npos);
  EXPECT_NE(errorOf([] { Node::loadString("a: [1, 2", "b.yaml"); }).find("b.yaml: expected valid YAML"),
            std::string::npos);
  EXPECT_EQ(errorOf([] { Node::loadString("- 1\n- 2\n", "c.yaml"); }),
            "c.yaml: expected a YAML map at the top level, got a sequence");
}

TEST(Config, NonFiniteNumbersAreRejected) {
  const Node n = Node::loadString("x: .nan\ny: .inf\n", "d.yaml");
  EXPECT_EQ(errorOf([&] { n.get<double>("x"); }), "d.yaml: key 'x': expected a number, got '.nan'");
  EXPECT_EQ(errorOf([&] { n.get<double>("y"); }), "d.yaml: key 'y': expected a number, got '.inf'");
}

TEST(Config, ResolvesPathsRelativeToTheFile) {
  const std::string path = testing::TempDir() + "undertow_config_test.yaml";
  std::ofstream(path) << "model: ../arm/x.xml\nabs: /etc/y\nlist:\n  - {a: 1}\n  - {a: 2}\n";
  const Node n = Node::loadFile(path);
  EXPECT_EQ(n.resolvePath(n.get<std::string>("abs")), "/etc/y");
  EXPECT_NE(n.resolvePath(n.get<std::string>("model")).find("arm/x.xml"), std::string::npos);
  EXPECT_EQ(n.child("list").at(1).get<int>("a"), 2);
  EXPECT_EQ(n.child("list").at(1).path(), "list[1]");
  EXPECT_NE(errorOf([&] { n.child("list").at(2); }).find("key 'list'"), std::string::npos);
  std::remove(path.c_str());
}

namespace {
void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}
}  // namespace

TEST(ConfigExtends, AVariantIsItsDifferences) {
  const undertow::test::TempDir dir("undertow-config");
  writeFile(dir.path() + "/base.yaml",
            "campaign:\n  gateway_config: ../gw.yaml\n  trial: {kp: [1, 2], kd: 3}\n  motions: [a, b]\nother: 1\n");
  writeFile(dir.path() + "/variant.yaml",
            "extends: base.yaml\ncampaign:\n  gateway_config: ../gw_bpl.yaml\n  trial: {kd: 4}\n  motions: [c]\n");
  const Node n = Node::loadFile(dir.path() + "/variant.yaml");
  EXPECT_FALSE(n.has("extends"));
  const Node c = n.child("campaign");
  EXPECT_EQ(c.get<std::string>("gateway_config"), "../gw_bpl.yaml");        // replaced
  EXPECT_EQ(c.child("trial").getVector("kp"), (std::vector<double>{1, 2}));  // kept from the base
  EXPECT_EQ(c.child("trial").get<int>("kd"), 4);                            // merged map, replaced key
  EXPECT_EQ(c.child("motions").size(), 1u);                                 // sequences replace
  EXPECT_EQ(n.get<int>("other"), 1);
  EXPECT_EQ(n.file(), dir.path() + "/variant.yaml");
  EXPECT_EQ(c.resolvePath("x.yaml"), dir.path() + "/x.yaml");
}

TEST(ConfigExtends, ChainsAndRefusesCyclesAndOtherDirectories) {
  const undertow::test::TempDir dir("undertow-config");
  writeFile(dir.path() + "/a.yaml", "x: 1\ny: 1\nz: 1\n");
  writeFile(dir.path() + "/b.yaml", "extends: a.yaml\ny: 2\n");
  writeFile(dir.path() + "/c.yaml", "extends: b.yaml\nz: 3\n");
  const Node n = Node::loadFile(dir.path() + "/c.yaml");
  EXPECT_EQ(n.get<int>("x"), 1);
  EXPECT_EQ(n.get<int>("y"), 2);
  EXPECT_EQ(n.get<int>("z"), 3);

  writeFile(dir.path() + "/loop.yaml", "extends: loop.yaml\n");
  EXPECT_NE(errorOf([&] { Node::loadFile(dir.path() + "/loop.yaml"); }).find("at most 8 levels"), std::string::npos);
  writeFile(dir.path() + "/far.yaml", "extends: ../a.yaml\n");
  const std::string far = errorOf([&] { Node::loadFile(dir.path() + "/far.yaml"); });
  EXPECT_NE(far.find("far.yaml"), std::string::npos) << far;
  EXPECT_NE(far.find("extends"), std::string::npos) << far;
  writeFile(dir.path() + "/missing.yaml", "extends: nowhere.yaml\n");
  EXPECT_NE(errorOf([&] { Node::loadFile(dir.path() + "/missing.yaml"); }).find("nowhere.yaml"), std::string::npos);
}

TEST(ConfigExtends, PaperBplIsPaperWithTheBplGateway) {
  const std::string src = undertow::test::sourceDir();
  const Node paper = Node::loadFile(src + "/config/campaign/paper.yaml");
  const Node bpl = Node::loadFile(src + "/config/campaign/paper_bpl.yaml");
  EXPECT_EQ(bpl.child("campaign").get<std::string>("gateway_config"), "../gateway/gateway_bpl.yaml");
  EXPECT_EQ(bpl.child("campaign").child("trial").getVector("kp"), paper.child("campaign").child("trial").getVector("kp"));
  EXPECT_EQ(bpl.child("campaign").child("motions").size(), paper.child("campaign").child("motions").size());
}

TEST(Environment, EveryOverrideIsInTheTableAndDocumented) {
  EXPECT_THROW(undertow::config::envValue("UNDERTOW_NOT_A_SETTING"), std::logic_error);
  std::ifstream docs(undertow::test::sourcePath("docs/operations.md"));
  ASSERT_TRUE(docs) << "docs/operations.md";
  const std::string text((std::istreambuf_iterator<char>(docs)), std::istreambuf_iterator<char>());
  std::set<std::string> names;
  for (std::size_t i = 0; i < undertow::config::kEnvironmentOverrideCount; ++i) {
    const std::string name = undertow::config::kEnvironmentOverrides[i].name;
    EXPECT_EQ(name.rfind("UNDERTOW_", 0), 0u) << name;
    EXPECT_TRUE(names.insert(name).second) << "twice: " << name;
    EXPECT_NE(text.find("`" + name + "`"), std::string::npos) << name << " is not in docs/operations.md";
    EXPECT_NO_THROW(undertow::config::envValue(name.c_str())) << name;
  }
}

TEST(Environment, IntegersAreCheckedNotClamped) {
  ::setenv("UNDERTOW_DDS_DOMAIN", "233", 1);
  const std::string e = errorOf([] { undertow::config::envInteger("UNDERTOW_DDS_DOMAIN", 0, 232); });
  EXPECT_NE(e.find("UNDERTOW_DDS_DOMAIN"), std::string::npos) << e;
  ::setenv("UNDERTOW_DDS_DOMAIN", "7", 1);
  EXPECT_EQ(undertow::config::envInteger("UNDERTOW_DDS_DOMAIN", 0, 232), 7);
  ::setenv("UNDERTOW_DDS_DOMAIN", "", 1);
  EXPECT_FALSE(undertow::config::envInteger("UNDERTOW_DDS_DOMAIN", 0, 232).has_value());
  ::unsetenv("UNDERTOW_DDS_DOMAIN");
}
