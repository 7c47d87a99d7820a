/// \file
/// \brief `Payload`: a rigid body carried by the tool, the one load description shared by the
/// chain's dynamics and the sensor policies (which need it without the dynamics kernels).
#pragma once

#include <forcesense/core/spatial.hpp>

namespace forcesense {

/// \brief A rigid body carried by the tool (a grasped object, an unmodelled tool weight): its
/// mass, its centre of gravity and, for the motion terms, its inertia tensor.
///
/// Every chain kernel that takes a payload checks it: a non-finite `mass` or `cog_tool` makes the
/// kernel fill its outputs with NaN and return false; kernels that use `inertia_cog`
/// (`inverse_dynamics`, the sensors' in-motion `internal`) also check it. The inertia defaults to
/// zero (a point mass), so `Payload{mass, cog}` keeps meaning what it always did; the weight
/// (quasi-static) models never read it.
struct Payload {
  double mass = 0.0;                      ///< [kg]; 0 for none
  Vector3 cog_tool = Vector3::Zero();     ///< centre of gravity in the tool frame [m]
  Matrix3 inertia_cog = Matrix3::Zero();  ///< inertia tensor about the CoG, tool-frame axes
                                          ///< [kg·m²], symmetric; zero: a point mass
};

}  // namespace forcesense
