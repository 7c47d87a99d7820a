// Fixture: a header that reaches no config.hpp (a breach).
#pragma once
