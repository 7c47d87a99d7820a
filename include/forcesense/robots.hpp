/// \file
/// \brief Module header: the robot descriptions (RRC K1207i, Schunk LWA3, Franka Panda, Barrett
/// Hand fingers).
#pragma once

#include <forcesense/robots/barrett_bh8.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>
