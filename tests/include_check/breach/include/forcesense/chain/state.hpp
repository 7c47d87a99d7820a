// Fixture: a public chain header that reaches up into the world layer (a breach).
#pragma once

#include <forcesense/config.hpp>
#include <forcesense/world/model.hpp>
