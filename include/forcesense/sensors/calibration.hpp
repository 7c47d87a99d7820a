/// \file
/// \brief Counts-to-units calibration, one header per method (sensors/calibration/): the six-axis
/// matrix and per-axis fits; joint torque sensor gain and offset (thesis eq. 5-1) from a known
/// load (eq. 5-4), from a full-turn gravity sweep, from the extremum of a partial sweep, and from
/// a joint least-squares fit of every joint at once against the chain's gravity model.
#pragma once

#include <forcesense/sensors/calibration/joint_fit.hpp>
#include <forcesense/sensors/calibration/joint_torque.hpp>
#include <forcesense/sensors/calibration/known_load.hpp>
#include <forcesense/sensors/calibration/six_axis.hpp>
#include <forcesense/sensors/calibration/six_axis_matrix.hpp>
#include <forcesense/sensors/calibration/six_axis_per_axis.hpp>
#include <forcesense/sensors/calibration/sweep.hpp>
#include <forcesense/sensors/calibration/sweep_extremum.hpp>
#include <forcesense/sensors/calibration/sweep_full.hpp>
