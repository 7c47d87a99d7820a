/// \file
/// \brief Module header: units, spatial types, distribution quantiles, health of per-cycle outputs,
/// status and input ranges of setup code.
#pragma once

#include <forcesense/core/health.hpp>
#include <forcesense/core/ranges.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
