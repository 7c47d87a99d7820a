/// \file
/// \brief Module header: D-H and axis (URDF) rows, compile-time chains, chain state, kinematics,
/// dynamics, the mass matrix and differential IK.
#pragma once

#include <forcesense/chain/axis_link.hpp>
#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dh_rows.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/ik.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/mass_matrix.hpp>
#include <forcesense/chain/motion.hpp>
#include <forcesense/chain/payload.hpp>
#include <forcesense/chain/state.hpp>
