/// \file
/// \brief Module header: per-sample filters and guards (block and running average, low-pass,
/// spike and stale guards) and their result type.
#pragma once

#include <forcesense/signal/filtered.hpp>
#include <forcesense/signal/filters.hpp>
