#include "undertow/planner/current_limit_table.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace undertow {

namespace {

[[noreturn]] void fail(const std::string& source, int line, const std::string& what) {
  throw std::invalid_argument(source + ", line " + std::to_string(line) + ": " + what);
}

std::vector<std::string> splitRow(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

CurrentLimitTable parseCurrentLimitTable(const std::string& text, int joints, const std::string& source) {
  if (joints < 1) throw std::invalid_argument(source + ": joints must be >= 1");
  std::istringstream in(text);
  std::string line;
  int line_no = 0, columns = 0;
  bool with_min = false;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::vector<std::string> cells = splitRow(line);
    if (columns == 0) {
      std::string expected = "t_s";
      for (int j = 0; j < joints; ++j) expected += ",u_max_" + std::to_string(j);
      std::string with_lower = expected;
      for (int j = 0; j < joints; ++j) with_lower += ",u_min_" + std::to_string(j);
      std::string got;
      for (std::size_t c = 0; c < cells.size(); ++c) got += (c > 0 ? "," : "") + cells[c];
      if (got != expected && got != with_lower) {
        fail(source, line_no, "header '" + got + "', expected '" + expected + "' or '" + with_lower + "'");
      }
      with_min = got == with_lower;
      columns = static_cast<int>(cells.size());
      continue;
    }
    if (static_cast<int>(cells.size()) != columns) {
      fail(source, line_no, std::to_string(cells.size()) + " values, expected " + std::to_string(columns));
    }
    std::vector<double> row;
    for (int c = 0; c < columns; ++c) {
      const std::string& cell = cells[static_cast<std::size_t>(c)];
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size() || errno != 0 || !std::isfinite(v)) {
        fail(source, line_no, "column " + std::to_string(c + 1) + " is '" + cell + "', expected a finite number");
      }
      row.push_back(v);
    }
    if (!rows.empty() && !(row[0] > rows.back()[0])) {
      fail(source, line_no, "t_s must increase strictly from row to row");
    }
    if (with_min) {
      for (int j = 0; j < joints; ++j) {
        if (!(row[static_cast<std::size_t>(1 + joints + j)] < row[static_cast<std::size_t>(1 + j)])) {
          fail(source, line_no, "joint " + std::to_string(j) + " needs u_min_" + std::to_string(j) + " < u_max_" +
                                    std::to_string(j));
        }
      }
    }
    rows.push_back(std::move(row));
  }
  if (columns == 0) fail(source, line_no, "no header line (t_s,u_max_0,...)");
  if (rows.size() < 2) fail(source, line_no, "at least two rows are needed");
  CurrentLimitTable t;
  const Eigen::Index R = static_cast<Eigen::Index>(rows.size());
  t.t_s.resize(R);
  t.u_max.resize(joints, R);
  if (with_min) t.u_min.resize(joints, R);
  for (Eigen::Index r = 0; r < R; ++r) {
    const std::vector<double>& row = rows[static_cast<std::size_t>(r)];
    t.t_s(r) = row[0];
    for (int j = 0; j < joints; ++j) {
      t.u_max(j, r) = row[static_cast<std::size_t>(1 + j)];
      if (with_min) t.u_min(j, r) = row[static_cast<std::size_t>(1 + joints + j)];
    }
  }
  return t;
}

CurrentLimitTable readCurrentLimitTable(const std::string& file, int joints) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read the current limit table " + file);
  std::ostringstream text;
  text << in.rdbuf();
  return parseCurrentLimitTable(text.str(), joints, file);
}

void sampleCurrentLimits(const CurrentLimitTable& table, const BaseGrid& grid, Eigen::MatrixXd& u_min_path,
                         Eigen::MatrixXd& u_max_path) {
  const Eigen::Index R = table.t_s.size();
  const double T1 = grid.duration(), tol = 1e-9 * std::max(1.0, T1);
  if (R < 2 || table.t_s(0) > tol || table.t_s(R - 1) < T1 - tol) {
    std::ostringstream os;
    os << "the current limit table covers t_s in [" << (R > 0 ? table.t_s(0) : 0.0) << ", "
       << (R > 0 ? table.t_s(R - 1) : 0.0) << "] s, the base motion [0, " << T1 << "] s";
    throw std::invalid_argument(os.str());
  }
  const Eigen::Index n = table.u_max.rows();
  u_max_path.resize(n, grid.samples);
  if (table.u_min.size() > 0) {
    u_min_path.resize(n, grid.samples);
  } else {
    u_min_path.resize(0, 0);
  }
  Eigen::Index r = 0;
  for (int k = 0; k < grid.samples; ++k) {
    const double t = std::min(std::max(grid.time(k), table.t_s(0)), table.t_s(R - 1));
    while (r + 2 < R && table.t_s(r + 1) < t) ++r;
    const double w = (t - table.t_s(r)) / (table.t_s(r + 1) - table.t_s(r));
    u_max_path.col(k) = (1.0 - w) * table.u_max.col(r) + w * table.u_max.col(r + 1);
    if (table.u_min.size() > 0) u_min_path.col(k) = (1.0 - w) * table.u_min.col(r) + w * table.u_min.col(r + 1);
  }
}

}  // namespace undertow
