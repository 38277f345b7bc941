#pragma once
// IDL samples shared by the DDS tests: a constant matrix and a 0.2 s hold
// request the gateway accepts.

#include <cstdint>
#include <string>
#include <vector>

#include "undertow_types.h"

namespace undertow::dds::test {

/// rows x cols, column-major, every column = per_row.
inline idl::Matrix constant(uint32_t rows, uint32_t cols, const std::vector<double>& per_row) {
  idl::Matrix m;
  m.rows(rows);
  m.cols(cols);
  m.data().resize(static_cast<std::size_t>(rows) * cols);
  for (uint32_t k = 0; k < cols; ++k)
    for (uint32_t j = 0; j < rows; ++j) m.data()[k * rows + j] = per_row[j];
  return m;
}

/// Hold a pose for 0.2 s at 1 kHz under PD: a request the gateway accepts.
inline idl::TrialRequest holdRequest(unsigned long long id, const std::string& purpose = "test") {
  idl::TrialRequest r;
  r.trial_id(id);
  r.motion_id("");
  r.purpose(purpose);
  r.control_period_s(0.001);
  r.reference_q_rad(constant(3, 200, {0.0, 0.3, -0.5}));
  r.reference_qd_rad_s(constant(3, 200, {0, 0, 0}));
  r.feedforward_A(constant(3, 200, {0, 0, 0}));
  r.kp_A_per_rad({8, 8, 8});
  r.kd_A_s_per_rad({0.4, 0.4, 0.4});
  r.current_min_A({-1.2, -1.2, -1.2});
  r.current_max_A({1.2, 1.2, 1.2});
  r.position_min_rad({-2.5, -1.5, -2.8});
  r.position_max_rad({2.5, 1.5, 2.8});
  r.velocity_max_rad_s({6, 6, 6});
  r.abort_on_saturation(false);
  return r;
}

}  // namespace undertow::dds::test
