#pragma once
// Test helper: the PromQL targets of deploy/grafana/undertow.json.
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "mini_json.hpp"

namespace undertow::metrics::testing {

struct PanelQuery {
  std::string panel_title;
  std::string ref_id;
  std::string expr;
  std::string raw_expr;
};

inline Json loadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  return Json::parse(text.str());
}

/// The dashboard's template variables and what the tests put in their place:
/// every deployment and campaign (the variables' allValue), a rate window of
/// a few 1 s scrapes, a range that holds the whole test.
inline const std::vector<std::pair<std::string, std::string>>& dashboardVariables() {
  static const std::vector<std::pair<std::string, std::string>> vars = {
      {"$__rate_interval", "30s"}, {"$__range", "1h"}, {"$deployment", ".+"}, {"$campaign", ".+"}};
  return vars;
}

/// `expr` with every dashboardVariables() name replaced by its test value.
inline std::string expandVariables(std::string expr) {
  for (const auto& [name, value] : dashboardVariables()) {
    for (std::size_t at = expr.find(name); at != std::string::npos; at = expr.find(name, at + value.size())) {
      expr.replace(at, name.size(), value);
    }
  }
  return expr;
}

/// Every target of every panel (rows' nested panels included), with the
/// template variables expanded (expandVariables); `raw_expr` keeps them.
inline std::vector<PanelQuery> dashboardQueries(const Json& dashboard) {
  std::vector<PanelQuery> out;
  std::vector<const Json*> stack;
  for (const Json& p : dashboard["panels"].array) stack.push_back(&p);
  for (std::size_t i = 0; i < stack.size(); ++i) {
    const Json& panel = *stack[i];
    if (panel.has("panels")) {
      for (const Json& p : panel["panels"].array) stack.push_back(&p);
    }
    if (!panel.has("targets")) continue;
    for (const Json& target : panel["targets"].array) {
      const std::string raw = target.has("expr") ? target["expr"].string : "";
      out.push_back({panel["title"].string, target.has("refId") ? target["refId"].string : "", expandVariables(raw), raw});
    }
  }
  return out;
}

}  // namespace undertow::metrics::testing
