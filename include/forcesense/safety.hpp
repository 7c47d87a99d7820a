/// \file
/// \brief Module header: the safety layer's verdicts (`Verdict`, `Decision`), the two-level
/// threshold monitor with per-step profiles, and the band-test collision detector.
#pragma once

#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/threshold.hpp>
#include <forcesense/safety/verdict.hpp>
