#pragma once
// IDL samples <-> core types (Eigen, undertow::math, undertow::planner).
//
// idl::Matrix is column-major (data[k * rows + j] = joint j, sample k), which
// is Eigen's default storage: conversion is a copy. Every IDL -> core
// conversion checks sizes and finiteness and throws std::invalid_argument
// naming the field (e.g. "TrialRequest.feedforward_A: 3 x 5400 needs 16200
// values, got 16199"). The check* functions return that message instead of
// throwing ("" = acceptable): they are the validators of the typed readers.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/math/dynamics_signature.hpp"
#include "undertow/math/signature.hpp"
#include "undertow/math/time_scale.hpp"
#include "undertow/planner/planner.hpp"
#include "undertow_types.h"

namespace undertow::dds {

// ---- matrices and vectors
idl::Matrix toIdl(const Eigen::MatrixXd& m);
/// Throws std::invalid_argument naming `field` on inconsistent sizes or
/// non-finite values.
Eigen::MatrixXd toEigen(const idl::Matrix& m, const std::string& field);
std::vector<double> toStd(const Eigen::VectorXd& v);
Eigen::VectorXd toEigen(const std::vector<double>& v, const std::string& field);

/// "" or what is wrong with the matrix (rows*cols vs data size, non-finite,
/// rows/cols different from expected ones when expected_* >= 0).
std::string checkMatrix(const idl::Matrix& m, const std::string& field, long expected_rows = -1,
                        long expected_cols = -1);
std::string checkVector(const std::vector<double>& v, const std::string& field, long expected_size = -1);

// ---- grids, time scales
idl::BaseGrid toIdl(const BaseGrid& g);
BaseGrid toCore(const idl::BaseGrid& g, const std::string& field);
/// r(t) = sum c_i t^i (basic motions: {0, k} uniform, {0, 1, 0.2} for r4).
idl::TimeScale polynomialTimeScale(const std::vector<double>& r_coefficients);
/// A SQUARED_SPEED sample of a TimeScale::Kind::SquaredSpeed scale (exact: the x
/// samples and, for a bent scale, its bends per interval).
idl::TimeScale squaredSpeedTimeScale(const TimeScale& scale);
idl::TimeScale sampledTimeScale(const BaseGrid& grid, const Eigen::VectorXd& lambda,
                                const Eigen::VectorXd& dlambda = Eigen::VectorXd());
/// A core scale as sent: uniform -> UNIFORM, polynomial -> POLYNOMIAL (both
/// read back bit for bit), sampled -> SAMPLED with lambda and lambda' at the
/// nodes of `grid`.
idl::TimeScale toIdl(const TimeScale& scale, const BaseGrid& grid);
/// Throws std::invalid_argument (field named) for bad coefficients/samples.
TimeScale toCore(const idl::TimeScale& ts, const std::string& field);

// ---- signature
idl::DynamicsSignature toIdl(const DynamicsSignature& s, const std::string& path_id);
/// Throws std::invalid_argument for a failed recovery (failure non-empty).
DynamicsSignature toCore(const idl::DynamicsSignature& s);
/// A failed recovery (failure non-empty) needs only consistent matrices.
std::string check(const idl::DynamicsSignature& s);

// ---- learned pattern
/// The core pattern (scale, period, u) of a LearnedPattern sample.
LearnedPattern toCore(const idl::LearnedPattern& p);
std::string check(const idl::LearnedPattern& p);

// ---- planner
PlannerLimits toCore(const idl::PlanRequest& r);
/// The request's planner options over `base` (the campaign config's):
/// subdivision 0 keeps base's, current_rate_max_A_s 0 = no rate limit,
/// bend_passes -1 keeps base's. Throws std::invalid_argument with
/// check(r, base)'s reason.
PlannerOptions toCore(const idl::PlanRequest& r, PlannerOptions base);
/// "" or why the request is refused. A current-rate limit (> 0) needs
/// bend_passes 0: the rate limit's rounds plan without bends
/// (PlannerOptions::bend_passes), so the combination is refused instead of
/// silently planning without them.
std::string check(const idl::PlanRequest& r);
/// check(r), and the same for the options over base: bend_passes -1 with a
/// rate limit is refused when base (the campaign config) has bend passes.
std::string check(const idl::PlanRequest& r, const PlannerOptions& base);
/// Plan::bend crosses as Plan.x_bend (empty = none), so the executed time
/// scale (campaign::planTimeScale) is the planner's model on both sides.
idl::Plan toIdl(const Plan& p, unsigned long long request_id);
Plan toCore(const idl::Plan& p);
/// Explicit conversions (no cast on the order): PLAN_ERROR (bad input, the
/// reason says what) has no core twin and becomes Infeasible.
idl::PlanStatus toIdl(PlanStatus status);
PlanStatus toCore(idl::PlanStatus status);
std::string check(const idl::Plan& p);

// ---- synthesis
std::string check(const idl::SynthesisRequest& r);
std::string check(const idl::TorquePattern& p);

// ---- trials (structure only; the gateway checks the physics of a request)
std::string check(const idl::TrialRequest& r);
std::string check(const idl::TrialResult& r);
std::string check(const idl::JointState& s);

// ---- campaign control and health (every sample type has a check)
/// Strings at most kMaxTextBytes, kind/state inside the enum, numbers finite
/// (CampaignReport: NaN allowed for a figure not known yet, never Inf or < 0).
constexpr std::size_t kMaxTextBytes = 4096;
std::string check(const idl::CampaignCommand& c);
std::string check(const idl::CampaignReport& r);
std::string check(const idl::Heartbeat& h);

}  // namespace undertow::dds
