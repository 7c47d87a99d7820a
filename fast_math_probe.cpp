#include <forcesense/world/model.hpp>
