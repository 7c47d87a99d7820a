/// \file
/// \brief Module header: isolation of the external part of a reading (`isolate`), bias (tare)
/// with staleness and drift monitoring, payload identification with a pose proposer, and the
/// sign-convention check of a six-axis sensor, contact points from a wrist wrench.
///
/// Per-cycle users include only `isolation/external.hpp` and `isolation/bias.hpp`; the setup
/// headers (`payload.hpp`, `sign_check.hpp`) bring Eigen's SVD.
#pragma once

#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/contact.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/multi_contact.hpp>
#include <forcesense/isolation/payload.hpp>
#include <forcesense/isolation/sign_check.hpp>
#include <forcesense/isolation/wrench_estimate.hpp>
