// Fixture for the include-direction self-test: a tree with known breaches.
#pragma once
