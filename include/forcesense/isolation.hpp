/// \file
/// \brief Module header: isolation of the external part of a reading (`isolate`, at rest and in
/// motion), joint friction and its identification, bias (tare)
/// with staleness and drift monitoring, payload identification with a pose proposer, and the
/// sign-convention check of a six-axis sensor, contact points from a wrist wrench, and which link
/// was hit, where (`isolate_collision` over a capsule model of the links).
///
/// Per-cycle users include only `isolation/external.hpp` and `isolation/bias.hpp`; the setup
/// headers (`payload.hpp`, `sign_check.hpp`, `friction_fit.hpp`) bring Eigen's SVD.
#pragma once

#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/collision.hpp>
#include <forcesense/isolation/contact.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/friction.hpp>
#include <forcesense/isolation/friction_fit.hpp>
#include <forcesense/isolation/link_geometry.hpp>
#include <forcesense/isolation/payload.hpp>
#include <forcesense/isolation/sign_check.hpp>
