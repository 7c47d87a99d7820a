/// \file
/// \brief Module header: D-H and axis (URDF) rows, compile-time chains, chain state, kinematics and
/// dynamics.
#pragma once

#include <forcesense/chain/axis_link.hpp>
#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dh_rows.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/payload.hpp>
#include <forcesense/chain/state.hpp>
