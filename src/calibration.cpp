// forcesense::setup, the sensor calibration fits (see world.cpp).
#include <forcesense/sensors/calibration.hpp>
