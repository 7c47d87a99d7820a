/// \file
/// \brief Geometric fits for world-model augmentation, one header each (world/fit/): lines,
/// planes, circles (free, and through a known point with a direction prior, for a door's hinge)
/// and polynomial curves with order escalation. The guide to which fit to use when, with the
/// measured comparison on short door arcs: docs/fitting.md.
#pragma once

#include <forcesense/world/fit/circle.hpp>
#include <forcesense/world/fit/circle_prior.hpp>
#include <forcesense/world/fit/common.hpp>
#include <forcesense/world/fit/line.hpp>
#include <forcesense/world/fit/plane.hpp>
#include <forcesense/world/fit/polynomial.hpp>
