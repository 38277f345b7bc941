#pragma once
// Per-sample current limits from a table (a thermal or payload model's
// output, a CSV file named in the planner configuration), sampled onto the
// base grid as PlannerLimits::u_min_path / u_max_path (planner.hpp).
//
// File format (text, comma separated; blank lines and lines starting with
// '#' are skipped): a header line
//
//     t_s,u_max_0,...,u_max_{n-1}                      (upper limits only)
//     t_s,u_max_0,...,u_max_{n-1},u_min_0,...,u_min_{n-1}
//
// then one row per base time t_s [s] (strictly increasing), limits in the
// pattern unit [A]. Between rows the limits are linear in t; the table must
// cover the base motion [0, T1] (first t_s <= 0, last t_s >= T1). At every
// row u_min_j < u_max_j. The planner imposes the tighter of these and the
// constant limits.

#include <Eigen/Core>

#include <string>

#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

struct CurrentLimitTable {
  Eigen::VectorXd t_s;    ///< row times [s], strictly increasing
  Eigen::MatrixXd u_max;  ///< joints x rows [A]
  Eigen::MatrixXd u_min;  ///< joints x rows [A], or empty (no lower limits in the file)
};

/// Reads the table (readCurrentLimitTable: from a file; parseCurrentLimitTable:
/// from its text, `source` names it in errors). Throws std::invalid_argument
/// naming the source, line and column on a wrong header, a row of the wrong
/// length, a non-finite or non-numeric value, times not increasing or
/// u_min >= u_max; std::runtime_error if the file cannot be read.
CurrentLimitTable parseCurrentLimitTable(const std::string& text, int joints, const std::string& source);
CurrentLimitTable readCurrentLimitTable(const std::string& file, int joints);

/// The table linearly interpolated at the grid's samples: u_max_path, and
/// u_min_path (empty if the table has no lower limits). Throws
/// std::invalid_argument if the table does not cover [0, grid.duration()].
void sampleCurrentLimits(const CurrentLimitTable& table, const BaseGrid& grid, Eigen::MatrixXd& u_min_path,
                         Eigen::MatrixXd& u_max_path);

}  // namespace undertow
