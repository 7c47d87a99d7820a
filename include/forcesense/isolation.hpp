/// \file
/// \brief Module header: the external part of a reading (`isolate`, at rest and in motion), joint
/// friction and its identification, bias (tare) with staleness and drift monitoring, payload
/// identification with a pose proposer, the sign-convention check of a six-axis sensor, the force
/// or wrench at a known point (`estimate_wrench`), contact points and fingertip forces from a
/// wrist wrench, and which link was hit, where (`isolate_collision` over a capsule model).
///
/// Per-cycle users include only the headers they call (`isolation/external.hpp`,
/// `isolation/bias.hpp`, ...); the setup headers (`payload.hpp`, `sign_check.hpp`,
/// `friction_fit.hpp`) bring Eigen's SVD.
#pragma once

#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/collision.hpp>
#include <forcesense/isolation/contact.hpp>
#include <forcesense/isolation/drift.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/friction.hpp>
#include <forcesense/isolation/friction_fit.hpp>
#include <forcesense/isolation/link_geometry.hpp>
#include <forcesense/isolation/multi_contact.hpp>
#include <forcesense/isolation/payload.hpp>
#include <forcesense/isolation/pose_proposal.hpp>
#include <forcesense/isolation/sign_check.hpp>
#include <forcesense/isolation/wrench_estimate.hpp>
