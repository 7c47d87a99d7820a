// forcesense::setup, the world fits: the one compiled copy of each instantiation that
// FORCESENSE_SETUP_INSTANCE names after a definition (config.hpp). CMake defines
// FORCESENSE_BUILDING_SETUP for the library's sources, which makes every such name an explicit
// instantiation definition; users of the library get FORCESENSE_COMPILED_SETUP, which makes it
// `extern`. One source per module, so the two compile in parallel; no header is in both.
#include <forcesense/world/fitting.hpp>
#include <forcesense/world/frames.hpp>
