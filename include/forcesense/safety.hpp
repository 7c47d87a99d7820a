/// \file
/// \brief Module header: the safety layer's verdicts (`Verdict`, `Decision`), the two-level
/// threshold monitor with per-step profiles, the band-test collision detector, detectability
/// (the largest force that might go undetected) and its check against body-region force limits,
/// threshold tuning from residual logs, and detection metrics against ground truth.
#pragma once

#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/force_limits.hpp>
#include <forcesense/safety/metrics.hpp>
#include <forcesense/safety/observer.hpp>
#include <forcesense/safety/sensitivity.hpp>
#include <forcesense/safety/threshold.hpp>
#include <forcesense/safety/tuning.hpp>
#include <forcesense/safety/verdict.hpp>
