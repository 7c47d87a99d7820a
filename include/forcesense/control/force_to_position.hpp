/// \file
/// \brief Managing contact forces through a position interface (thesis section 5.4, Figure 5-7;
/// 6.2.2.3-6.2.2.5): `HybridForceController` (control/hybrid.hpp), a per-axis force error to
/// position increment law with hybrid force/position selection, and `WrenchNulling`
/// (control/wrench_nulling.hpp), small rotations that drive chosen wrench components to zero.
#pragma once

#include <forcesense/control/hybrid.hpp>
#include <forcesense/control/wrench_nulling.hpp>
