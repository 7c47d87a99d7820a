/// \file
/// \brief Module header: the control layer's sign convention and task frame, hybrid
/// force/position control through a position interface with torque nulling, the contact
/// stiffness estimate and gain bound, and admittance control.
#pragma once

#include <forcesense/control/admittance.hpp>
#include <forcesense/control/hybrid.hpp>
#include <forcesense/control/stiffness.hpp>
#include <forcesense/control/task.hpp>
#include <forcesense/control/wrench_nulling.hpp>
