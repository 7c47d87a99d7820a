/// \file
/// \brief Umbrella header: every public module of forcesense.
///
/// Include an area's module header (`forcesense/chain.hpp`) or a single feature header
/// (`forcesense/chain/kinematics.hpp`) instead to keep compile times down.
#pragma once

#include <forcesense/chain.hpp>
#include <forcesense/control.hpp>
#include <forcesense/core.hpp>
#include <forcesense/isolation.hpp>
#include <forcesense/robots.hpp>
#include <forcesense/safety.hpp>
#include <forcesense/sensors.hpp>
#include <forcesense/signal.hpp>
#include <forcesense/tasks.hpp>
#include <forcesense/world.hpp>
