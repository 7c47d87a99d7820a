/// \file
/// \brief `Payload`: a point mass carried by the tool, the one load description shared by the
/// chain's dynamics and the sensor policies (which need it without the dynamics kernels).
#pragma once

#include <forcesense/core/spatial.hpp>

namespace forcesense {

/// \brief A point mass carried by the tool (a grasped object, an unmodelled tool weight).
///
/// Every chain kernel that takes a payload checks it: a non-finite `mass` or `cog_tool` makes the
/// kernel fill its outputs with NaN and return false.
struct Payload {
  double mass = 0.0;                   ///< [kg]; 0 for none
  Vector3 cog_tool = Vector3::Zero();  ///< centre of gravity in the tool frame [m]
};

}  // namespace forcesense
