/// \file
/// \brief Module header: workpiece frames, geometric fits and the world model.
#pragma once

#include <forcesense/world/fitting.hpp>
#include <forcesense/world/frames.hpp>
#include <forcesense/world/model.hpp>
