/// \file
/// \brief Module header: the safety layer's verdicts (`Verdict`, `Decision`), the two-level
/// threshold monitor with per-step profiles, the band-test collision detector, detectability
/// (the largest force that might go undetected), threshold tuning from residual logs, and
/// detection metrics against ground truth.
#pragma once

#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/metrics.hpp>
#include <forcesense/safety/sensitivity.hpp>
#include <forcesense/safety/threshold.hpp>
#include <forcesense/safety/tuning.hpp>
#include <forcesense/safety/verdict.hpp>
