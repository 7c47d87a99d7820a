/// \file
/// \brief Module header: units, spatial types, status.
#pragma once

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
