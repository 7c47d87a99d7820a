/// \file
/// \brief Workpiece frames from touched or seen points, one header each: the three-point frame
/// (world/three_point_frame.hpp), a frame refined as touches arrive (plane, then edge, then corner;
/// world/frame_builder.hpp), and the cabinet's vision frame (world/vision_frame.hpp).
///
/// All points and directions are expressed in one fixed frame called "world" here (the robot's
/// Global or base frame); every result is `T_world_workpiece`, the pose of the workpiece frame in
/// that frame [m]. The functions are setup code: they allocate only for error messages and
/// return `Expected`/`Status`; nothing throws.
///
/// Degenerate geometry is refused with a message that names the measure and the threshold:
/// - two points closer than `FrameTolerances::min_length` [m] are coincident;
/// - two directions a and b whose sine `|a × b| / (|a| |b|)` is below
///   `FrameTolerances::min_sine` are (nearly) parallel; for three points this is the sine of the
///   angle between the edge vectors p2 − p1 and p3 − p1, i.e. the points are nearly collinear.
///   With touch noise σ [m] on edges of length L [m], the angular error of a normal grows like
///   σ / (L · sine), which is why a small sine is refused rather than used.
#pragma once

#include <forcesense/world/frame_builder.hpp>
#include <forcesense/world/three_point_frame.hpp>
#include <forcesense/world/vision_frame.hpp>
