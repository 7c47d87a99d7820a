// The one copy of the fits that the tests link to (see compiled_fits.hpp).
#include "support/compiled_fits.hpp"

namespace forcesense {
FORCESENSE_TEST_FITS()
}  // namespace forcesense
