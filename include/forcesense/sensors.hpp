/// \file
/// \brief Module header: sensor-policy concepts, the wrist six-axis sensor, joint torque sensors,
/// the contact skin and their calibration.
#pragma once

#include <forcesense/sensors/calibration.hpp>
#include <forcesense/sensors/concepts.hpp>
#include <forcesense/sensors/contact_skin.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>
#include <forcesense/sensors/six_axis.hpp>
