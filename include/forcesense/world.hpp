/// \file
/// \brief Module header: workpiece frames, geometric fits, the world model's features and the
/// model itself, and the fits as features.
#pragma once

#include <forcesense/world/features.hpp>
#include <forcesense/world/fit_features.hpp>
#include <forcesense/world/fitting.hpp>
#include <forcesense/world/frames.hpp>
#include <forcesense/world/model.hpp>
