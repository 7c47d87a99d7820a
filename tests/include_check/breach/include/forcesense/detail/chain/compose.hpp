// Fixture: a detail header that includes a public header (a breach) and misses config.hpp.
#pragma once

#include <forcesense/chain/state.hpp>
