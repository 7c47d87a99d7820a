// The demos' --plot (shared with the cabinet-door demo, as json.hpp): gnuplot scripts built with
// printf-style lines, and one gnuplot run that renders them.
#pragma once

#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace rrc_demo {

/// Appends printf-formatted text to `s` (one line of a script; at most 1023 characters).
[[gnu::format(printf, 2, 3)]] inline void add(std::string& s, const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  s += buf;
}

/// Checks that gnuplot runs and creates `dir`; returns a notice ("" when the plots can be made).
inline std::string prepare_plots(const std::string& dir) {
  if (std::system("gnuplot --version > /dev/null 2>&1") != 0) {
    return "gnuplot not found: no plots written (install gnuplot for --plot)";
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  return ec ? "cannot create " + dir + ": " + ec.message() : std::string();
}

/// Writes `script` to dir/plots.gp and runs gnuplot on it; returns a notice ("" when it ran).
inline std::string render_plots(const std::string& dir, const std::string& script) {
  const std::string path = dir + "/plots.gp";
  {
    std::ofstream f(path);
    f << script;
    if (!f) {
      return "cannot write " + path;
    }
  }
  if (std::system(("gnuplot '" + path + "' > /dev/null 2>&1").c_str()) != 0) {
    return "gnuplot failed on " + path;
  }
  return {};
}

}  // namespace rrc_demo
