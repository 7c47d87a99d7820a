// rrc_collision: the thesis' collision-detection demonstration end to end on the simulated
// RRC K1207i (forcesense_sim): calibration, model validation, thresholds, collision run,
// detectability and fault run. `--help` lists the options.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <unistd.h>

#include "demo.hpp"
#include "report.hpp"

namespace {

constexpr const char* usage =
    "usage: rrc_collision [--seed N] [--json] [--csv DIR] [--plot DIR] [--quick] [--help]\n"
    "\n"
    "Runs the thesis' collision-detection demonstration on a simulated RRC K1207i (base axis\n"
    "horizontal, joint torque sensors with the gains and offsets of thesis Table 6-1, noise and\n"
    "integer counts, 50 Hz): (1) calibration by the hanging-mass and sweep methods and the joint\n"
    "least-squares fit, (2) model validation, (3) thresholds from free motion, (4) a collision\n"
    "run with random collisions on links 3 to 7, (5) the largest force that may go undetected,\n"
    "(6) a fault run (dropout, NaN, spike, stuck, saturation, bias drift, late samples, each\n"
    "with a collision during and one after its window). Prints what each step found.\n"
    "\n"
    "  --seed N    seed of every random number (default 1); the same seed, the same numbers\n"
    "  --json      print one JSON object (SI units) instead of the report\n"
    "  --csv DIR   write the logs as CSV files into DIR\n"
    "  --plot DIR  render PNG plots into DIR with gnuplot\n"
    "  --quick     a smaller scenario (for tests)\n"
    "  --help      this text\n";

bool parse_seed(std::string_view s, unsigned long long& out) {
  if (s.empty() || s.size() > 20) {
    return false;
  }
  unsigned long long v = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') {
      return false;
    }
    const auto d = static_cast<unsigned long long>(c - '0');
    if (v > (~0ULL - d) / 10ULL) {
      return false;
    }
    v = v * 10ULL + d;
  }
  out = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  rrc_demo::Options options;
  bool json = false;
  bool quick = false;
  std::string csv_dir;
  std::string plot_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const auto need_value = [&](const char* name) -> const char* {
      if (i + 1 >= argc || argv[i + 1][0] == '\0') {
        std::fprintf(stderr, "rrc_collision: %s needs a value\n%s", name, usage);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--seed") {
      const char* v = need_value("--seed");
      unsigned long long seed = 0;
      if (!parse_seed(v, seed)) {
        std::fprintf(stderr, "rrc_collision: --seed: '%s' is not a non-negative integer\n", v);
        return 2;
      }
      options.seed = seed;
    } else if (a == "--json") {
      json = true;
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--csv") {
      csv_dir = need_value("--csv");
    } else if (a == "--plot") {
      plot_dir = need_value("--plot");
    } else {
      std::fprintf(stderr, "rrc_collision: unknown option '%s'\n%s", argv[i], usage);
      return 2;
    }
  }
  if (quick) {
    options.rest_samples = 2000;
    options.free_moves = 8;
    options.check_moves = 6;
    options.collision_moves = 12;
    options.fault_moves = 6;
  }
  // Progress goes to stderr so that --json keeps stdout to the one object: a live line on a
  // terminal, else one line per finished step.
  const bool tty = isatty(fileno(stderr)) != 0;
  options.progress = [tty, last = std::string()](const std::string& step, double f) mutable {
    if (tty) {
      if (step != last && !last.empty()) {
        std::fputc('\n', stderr);
      }
      std::fprintf(stderr, "\r  %s ... %3.0f %%", step.c_str(), 100.0 * f);
    } else if (f >= 1.0 && step != last) {
      std::fprintf(stderr, "  %s ... done\n", step.c_str());
    }
    last = f >= 1.0 && !tty ? step : (tty ? step : last);
    std::fflush(stderr);
  };
  const rrc_demo::Result r = rrc_demo::run(options);
  if (tty) {
    std::fputc('\n', stderr);
  }
  int status = 0;
  if (!csv_dir.empty()) {
    const std::string err = rrc_demo::write_csv(r, csv_dir);
    if (!err.empty()) {
      std::fprintf(stderr, "rrc_collision: %s\n", err.c_str());
      status = 1;
    }
  }
  if (!plot_dir.empty()) {
    const std::string note = rrc_demo::write_plots(r, plot_dir);
    if (!note.empty()) {
      std::fprintf(stderr, "rrc_collision: %s\n", note.c_str());
    }
  }
  if (json) {
    std::fputs(rrc_demo::json_report(r).c_str(), stdout);
    std::fputc('\n', stdout);
  } else {
    std::fputs(rrc_demo::text_report(r).c_str(), stdout);
  }
  return status;
}
