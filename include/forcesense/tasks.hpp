/// \file
/// \brief Module header: task procedures built on the other areas (the cabinet door).
#pragma once

#include <forcesense/tasks/door_opening.hpp>
#include <forcesense/tasks/latch.hpp>
