// The demo's outputs: the console report, the JSON object, the CSV logs and the gnuplot plots.
#pragma once

#include <string>

#include "demo.hpp"

namespace rrc_demo {

/// The readable report of every step.
std::string text_report(const Result& r);

/// One JSON object, SI units (see --help).
std::string json_report(const Result& r);

/// Writes the logs as CSV files into `dir` (created if missing); returns an error message or "".
std::string write_csv(const Result& r, const std::string& dir);

/// Renders PNG plots into `dir` through gnuplot; returns a notice ("" when all went well).
std::string write_plots(const Result& r, const std::string& dir);

}  // namespace rrc_demo
