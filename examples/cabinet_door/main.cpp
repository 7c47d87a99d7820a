// cabinet_door: the thesis' cabinet-door demonstration (section 6.2) end to end on the simulated
// LWA3, ATI Gamma, Barrett hand and cabinet (forcesense_sim), run by DoorOpening
// (forcesense/tasks/door_opening.hpp). `--help` lists the options.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>

#include "demo.hpp"
#include "fault_trials.hpp"
#include "gnuplot.hpp"
#include "json.hpp"

namespace {

namespace fs = forcesense;
using rrc_demo::JsonWriter;

constexpr const char* usage =
    "usage: cabinet_door [--seed N] [--trials N] [--push] [--knob] [--faults] [--json]\n"
    "                    [--csv DIR] [--plot DIR] [--help]\n"
    "\n"
    "Opens a simulated cabinet door with the thesis' five steps (vision estimate, touch and\n"
    "align, lift the latch, pull ajar fitting the hinge, open to 90 deg) on a simulated Schunk\n"
    "LWA3 with an ATI Gamma and a Barrett hand, and prints each step's findings against the\n"
    "truth. The cabinet (radius 0.3-0.6 m, hinge side, latch height, latch force, face\n"
    "stiffness, hinge friction) and the vision error (up to 2 cm and 5 deg) are drawn from the\n"
    "seed.\n"
    "\n"
    "  --seed N    seed of the cabinet, the vision error, bias and noise (default 1)\n"
    "  --trials N  Monte Carlo: N cabinets with seeds N0, N0+1, ... (N0 = --seed); a failure's\n"
    "              seed reruns it alone with --seed\n"
    "  --push      doors that swing away from the robot, opened with the push policy (step 4\n"
    "              pushes into the face, step 5 follows the arc inward)\n"
    "  --knob      latches that are knobs turned by a lever (axis 8 cm from the lever's end),\n"
    "              released with the turn-a-knob policy (step 3 follows the lever's arc)\n"
    "  --faults    fault mode: each fault kind (dropout, NaN, spike, stuck, saturation, bias\n"
    "              drift, late samples) injected on the F/T samples of cabinet --seed, alone\n"
    "              and with a 30 N push during it; prints each stop and its reason\n"
    "  --json      print one JSON object (SI units) instead of the report\n"
    "  --csv DIR   write the single run's per-cycle log and arc as CSV files into DIR\n"
    "  --plot DIR  render the single run's arc with the hinge fits (cf. thesis Figure 6-10) and\n"
    "              its force per step with the limit as PNG files into DIR, with gnuplot\n"
    "  --help      this text\n";

bool parse_uint(std::string_view s, unsigned long long& out) {
  if (s.empty() || s.size() > 19) {
    return false;
  }
  unsigned long long v = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') {
      return false;
    }
    v = v * 10ULL + static_cast<unsigned long long>(c - '0');
  }
  out = v;
  return true;
}

constexpr double lbf4 = fs::units::from_lbf(4.0);

void step_json(JsonWriter& j, const door_demo::TrialResult& r) {
  j.key("steps").begin_array();
  for (std::size_t k = 0; k < fs::door_step_count; ++k) {
    const auto s = static_cast<fs::DoorStep>(k);
    const int reached = r.steps_reached;
    const char* status = static_cast<int>(k) + 1 < reached    ? "done"
                         : static_cast<int>(k) + 1 == reached ? (r.success ? "done" : "stopped")
                                                              : "not_reached";
    j.begin_object();
    j.key("step").value(static_cast<int>(k) + 1).key("name").value(fs::to_string(s));
    j.key("status").value(status);
    j.key("max_force_n").value(r.status.max_force[k]);
    j.key("max_true_force_n").value(r.max_true_force_step[k]);
    j.key("limit_n").value(lbf4);
    j.key("time_s").value(r.status.step_time[k]);
    const auto& f = r.status.findings;
    j.key("findings").begin_object();
    j.key("truth").begin_object();
    switch (s) {
      case fs::DoorStep::vision:
        j.end_object();
        j.key("latch_estimate_m").begin_array();
        for (int i = 0; i < 3; ++i) {
          j.value(r.vision.latch(i));
        }
        j.end_array();
        j.key("vision_error_m").value(r.vision.position_error);
        j.key("vision_angle_error_rad").value(r.vision.angle_error);
        break;
      case fs::DoorStep::touch:
        j.key("face_yaw_rad").value(r.cabinet.face_yaw).end_object();
        j.key("plane_found").value(f.plane_found);
        j.key("plane_angle_error_rad").value(r.plane_angle_error);
        break;
      case fs::DoorStep::lift_latch:
        j.key("latch_m").begin_array();
        for (int i = 0; i < 3; ++i) {
          j.value(r.cabinet.latch(i));
        }
        j.end_array().key("latch_force_n").value(r.cabinet.latch_force);
        j.key("knob").value(r.cabinet.knob).key("turn_rad").value(r.true_latch_turn).end_object();
        j.key("latch_found").value(f.latch_found);
        j.key("latch_error_m").value(r.latch_error);
        j.key("turn_rad").value(f.latch_turn);
        break;
      case fs::DoorStep::pull_ajar:
        j.key("hinge_m").begin_array().value(r.true_hinge.x()).value(r.true_hinge.y()).end_array();
        j.key("radius_m").value(r.true_radius);
        j.key("hinge_left").value(r.cabinet.hinge_left).end_object();
        j.key("hinge_error_m").value(r.hinge_error_pull);
        j.key("hyper_hinge_error_m").value(r.hyper_error_pull);
        j.key("pull_angle_rad").value(r.pull_angle);
        j.key("arc_points").value(static_cast<int>(r.pull_points));
        break;
      case fs::DoorStep::open:
        j.key("door_angle_rad").value(r.door_angle).end_object();
        j.key("hinge_found").value(f.hinge_found);
        j.key("hinge_m").begin_array().value(f.hinge.x()).value(f.hinge.y()).end_array();
        j.key("radius_m").value(f.radius);
        j.key("hinge_sd_m").value(f.hinge_sd);
        j.key("hinge_error_m").value(r.hinge_error);
        j.key("radius_error_m").value(r.radius_error);
        j.key("hinge_left").value(f.side == fs::HingeSide::left);
        j.key("side_sigmas").value(f.side_sigmas);
        j.key("angle_reached_rad").value(f.angle);
        j.key("palm_turn").value(r.palm_turn);
        break;
    }
    j.end_object();
    j.end_object();
  }
  j.end_array();
}

std::string single_json(const door_demo::TrialResult& r) {
  JsonWriter j;
  j.begin_object();
  j.key("seed").value(static_cast<unsigned long long>(r.seed));
  step_json(j, r);
  j.key("summary").begin_object();
  j.key("success").value(r.success);
  j.key("parkings").value(r.parkings);
  j.key("stop_step").value(r.stop_step);
  j.key("reason").value(r.reason);
  double mf = 0.0;
  for (const double m : r.status.max_force) {
    mf = std::max(mf, m);
  }
  j.key("max_force_n").value(mf);
  j.key("max_true_force_n").value(r.max_true_force);
  j.key("overshoot_n").value(r.overshoot);
  j.key("sim_time_s").value(r.sim_time);
  j.end_object();
  j.end_object();
  return j.str();
}

std::string mc_json(const door_demo::MonteCarlo& mc) {
  JsonWriter j;
  j.begin_object();
  j.key("trials").value(mc.trials);
  j.key("successes").value(mc.successes);
  j.key("success_rate").value(mc.success_rate);
  j.key("hinge_error_m").begin_object().key("median").value(mc.hinge_median);
  j.key("p95")
      .value(mc.hinge_p95)
      .key("fit")
      .value("circle through the first contact with the face prior, end of step 4")
      .end_object();
  j.key("hyper_hinge_error_m").begin_object().key("median").value(mc.hyper_median);
  j.key("p95")
      .value(mc.hyper_p95)
      .key("fit")
      .value("free Hyper fit on the same step-4 arcs")
      .end_object();
  j.key("final_hinge_error_m").begin_object().key("median").value(mc.final_hinge_median);
  j.key("p95").value(mc.final_hinge_p95).end_object();
  j.key("side_correct_rate").value(mc.side_correct_rate);
  j.key("reparked").value(mc.reparked);
  j.key("max_force_n").value(mc.max_force);
  j.key("max_true_force_n").value(mc.max_true_force);
  j.key("limit_n").value(lbf4);
  j.key("max_overshoot_n").value(mc.max_overshoot);
  j.key("failures").begin_array();
  for (const auto& f : mc.failures) {
    j.begin_object().key("seed").value(static_cast<unsigned long long>(f.seed));
    j.key("step").value(f.step).key("reason").value(f.reason).end_object();
  }
  j.end_array();
  j.end_object();
  return j.str();
}

void text_report(const door_demo::TrialResult& r) {
  std::printf(
      "cabinet_door, seed %llu: radius %.3f m, hinge %s, latch (%.3f, %.3f, %.3f) m, latch force "
      "%.2f N\n",
      static_cast<unsigned long long>(r.seed), r.cabinet.radius,
      r.cabinet.hinge_left ? "left" : "right", r.cabinet.latch.x(), r.cabinet.latch.y(),
      r.cabinet.latch.z(), r.cabinet.latch_force);
  std::printf("vision error %.1f mm, %.2f deg; base parked %d time%s\n",
              1e3 * r.vision.position_error, fs::units::to_deg(r.vision.angle_error), r.parkings,
              r.parkings == 1 ? "" : "s");
  const auto& f = r.status.findings;
  for (std::size_t k = 0; k < fs::door_step_count; ++k) {
    std::printf("  step %zu %-11s max force %6.2f N (limit %.2f)  time %6.2f s\n", k + 1,
                fs::to_string(static_cast<fs::DoorStep>(k)), r.status.max_force[k], lbf4,
                r.status.step_time[k]);
  }
  std::printf("  door plane: angle error %.3f deg\n", fs::units::to_deg(r.plane_angle_error));
  std::printf("  latch point: error %.1f mm\n", 1e3 * r.latch_error);
  if (r.cabinet.knob) {
    std::printf("  knob: turned %.1f deg, truth %.1f deg (it releases at %.1f deg)\n",
                fs::units::to_deg(f.latch_turn), fs::units::to_deg(r.true_latch_turn),
                fs::units::to_deg(r.cabinet.knob_release));
  }
  std::printf(
      "  hinge: (%.4f, %.4f) m, truth (%.4f, %.4f); error %.1f mm (sd %.1f mm); radius %.4f m, "
      "truth %.4f; side %s (%s)\n",
      f.hinge.x(), f.hinge.y(), r.true_hinge.x(), r.true_hinge.y(), 1e3 * r.hinge_error,
      1e3 * f.hinge_sd, f.radius, r.true_radius, f.side == fs::HingeSide::left ? "left" : "right",
      r.side_correct ? "right" : "wrong");
  std::printf(
      "  end of step 4: prior fit error %.1f mm, free Hyper fit on the same arc %.1f mm, pulled to "
      "%.1f deg\n",
      1e3 * r.hinge_error_pull, 1e3 * r.hyper_error_pull, fs::units::to_deg(r.pull_angle));
  std::printf("  angle reached %.1f deg (door truth %.1f deg), the palm turning %.2f of the door\n",
              fs::units::to_deg(f.angle), fs::units::to_deg(r.door_angle), r.palm_turn);
  std::printf("%s\n",
              r.success ? "door open" : ("stopped in " + r.stop_step + ": " + r.reason).c_str());
}

bool write_csv(const door_demo::TrialResult& r, const std::string& dir) {
  std::ofstream log(dir + "/cabinet_door_log.csv");
  std::ofstream arc(dir + "/cabinet_door_arc.csv");
  if (!log || !arc) {
    return false;
  }
  log << "t_s,step,force_n,true_force_n,door_angle_rad,palm_x_m,palm_y_m,palm_z_m,command_x_m,"
         "command_y_m,command_z_m\n";
  for (const auto& l : r.log) {
    log << l.t << ',' << l.step + 1 << ',' << l.force << ',' << l.true_force << ',' << l.door_angle;
    for (const auto* p : {&l.palm, &l.command}) {
      log << ',' << p->x() << ',' << p->y() << ',' << p->z();
    }
    log << '\n';
  }
  arc << "x_m,y_m\n";
  for (const auto& p : r.arc) {
    arc << p.x() << ',' << p.y() << '\n';
  }
  return static_cast<bool>(log) && static_cast<bool>(arc);
}

// arc.png: the recorded grasp-point arc with the hinge fits and the true hinge (thesis Figure
// 6-10); force.png: the force norm per step against the 4 lbf limit.
std::string write_plots(const door_demo::TrialResult& r, const std::string& dir) {
  using rrc_demo::add;
  if (std::string notice = rrc_demo::prepare_plots(dir); !notice.empty()) {
    return notice;
  }
  {
    std::ofstream arc(dir + "/arc_plot.dat");
    for (std::size_t i = 0; i < r.arc.size(); ++i) {
      arc << r.arc[i].x() << ' ' << r.arc[i].y() << ' ' << (i < r.pull_points ? 4 : 5) << '\n';
    }
    std::ofstream hinges(dir + "/hinges_plot.dat");
    hinges << r.true_hinge.x() << ' ' << r.true_hinge.y() << '\n';
    std::ofstream force(dir + "/force_plot.dat");
    for (const auto& l : r.log) {
      force << l.t << ' ' << l.step + 1 << ' ' << l.force << ' ' << l.true_force << '\n';
    }
    if (!arc || !hinges || !force) {
      return "cannot write the plot data into " + dir;
    }
  }
  std::string g;
  add(g, "reset\nset terminal pngcairo size 800,800 font 'sans,10'\nset output '%s/arc.png'\n",
      dir.c_str());
  add(g, "set size ratio -1\nset grid\nset key outside bottom center horizontal\n");
  add(g, "set xlabel 'Global x [m]'\nset ylabel 'Global y [m]'\n");
  add(g, "set title 'Cabinet seed %llu: grasp-point arc and hinge fits'\n",
      static_cast<unsigned long long>(r.seed));
  add(g, "set parametric\nset trange [0:2*pi]\nset samples 2000\n");
  // The view: the arc and the true hinge, 5 cm around them.
  Eigen::Vector2d lo = r.true_hinge;
  Eigen::Vector2d hi = r.true_hinge;
  for (const auto& p : r.arc) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  add(g, "set xrange [%.4f:%.4f]\nset yrange [%.4f:%.4f]\n", lo.x() - 0.05, hi.x() + 0.05,
      lo.y() - 0.05, hi.y() + 0.05);
  std::string curves;
  const auto circle = [&](const Eigen::Vector2d& c, double radius, const char* style,
                          const char* title) {
    if (radius > 0.0) {
      add(curves, "%.6f + %.6f * cos(t), %.6f + %.6f * sin(t) w l %s t '%s', ", c.x(), radius,
          c.y(), radius, style, title);
    }
  };
  const auto& f = r.status.findings;
  circle(r.pull_hinge, r.pull_radius, "lw 1.5 lc rgb '#1f77b4'", "prior fit, end of step 4");
  circle(r.hyper_hinge, r.hyper_radius, "dt 2 lc rgb '#d62728'", "free Hyper fit, step-4 arc");
  circle(f.hinge, f.hinge_found ? f.radius : 0.0, "lc rgb '#2ca02c'", "prior fit, whole arc");
  // The circles first, the recorded points over them.
  g += "plot " + curves;
  add(g,
      "'%s/arc_plot.dat' u ($3 == 4 ? $1 : 1/0):2 w p pt 7 ps 0.5 lc rgb 'black' "
      "t 'arc, step 4', '' u ($3 == 5 ? $1 : 1/0):2 w p pt 7 ps 0.3 lc rgb '#ff7f0e' "
      "t 'arc, step 5', '%s/hinges_plot.dat' u 1:2 w p pt 2 ps 2 lc rgb 'black' "
      "t 'true hinge'\n",
      dir.c_str(), dir.c_str());
  add(g, "reset\nset terminal pngcairo size 1000,450 font 'sans,10'\nset output '%s/force.png'\n",
      dir.c_str());
  add(g, "set grid\nset xlabel 'time [s]'\nset ylabel 'force norm [N]'\nset key top left\n");
  add(g, "set title 'Contact force per step (colour: step 1-5) and the 4 lbf limit'\n");
  add(g,
      "plot '%s/force_plot.dat' u 1:3:2 w l lc variable lw 1.2 t 'measured (isolated)', "
      "'' u 1:4 w l lc rgb '#7f7f7f' t 'true contact', %.4f w l dt 2 lc rgb 'black' "
      "t '4 lbf'\n",
      dir.c_str(), lbf4);
  return rrc_demo::render_plots(dir, g);
}

}  // namespace

int main(int argc, char** argv) {
  unsigned long long seed = 1;
  unsigned long long trials = 0;
  bool json = false;
  bool faults = false;
  bool push = false;
  bool knob = false;
  std::string csv_dir;
  std::string plot_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const auto value = [&](const char* name) -> std::string_view {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "cabinet_door: %s needs a value\n%s", name, usage);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--seed") {
      if (!parse_uint(value("--seed"), seed)) {
        std::fprintf(stderr, "cabinet_door: --seed needs a non-negative integer\n");
        return 2;
      }
    } else if (a == "--trials") {
      if (!parse_uint(value("--trials"), trials) || trials < 1 || trials > 100000) {
        std::fprintf(stderr, "cabinet_door: --trials needs an integer in 1..100000\n");
        return 2;
      }
    } else if (a == "--json") {
      json = true;
    } else if (a == "--push") {
      push = true;
    } else if (a == "--knob") {
      knob = true;
    } else if (a == "--faults") {
      faults = true;
    } else if (a == "--csv") {
      csv_dir = std::string(value("--csv"));
    } else if (a == "--plot") {
      plot_dir = std::string(value("--plot"));
    } else {
      std::fprintf(stderr, "cabinet_door: unknown option '%s'\n%s", argv[i], usage);
      return 2;
    }
  }
  if (faults) {
    const auto ft = door_demo::run_fault_trials(seed);
    int stopped = 0;
    int named = 0;
    int pushes_stopped = 0;
    for (const auto& f : ft) {
      stopped += f.stopped_in_window ? 1 : 0;
      named += !f.with_push && f.reason_names_fault ? 1 : 0;
      pushes_stopped += f.with_push && f.stopped_by_push_end ? 1 : 0;
    }
    if (json) {
      JsonWriter j;
      j.begin_object();
      j.key("seed").value(seed);
      j.key("fault_trials").value(static_cast<int>(ft.size()));
      j.key("stopped_in_window").value(stopped);
      j.key("reasons_naming_the_fault").value(named);
      j.key("pushes_stopped_by_their_end").value(pushes_stopped);
      j.key("trials").begin_array();
      for (const auto& f : ft) {
        j.begin_object();
        j.key("kind").value(fs::sim::to_string(f.fault.kind));
        j.key("axis").value(f.fault.joint);
        j.key("start_s").value(f.fault.start_s).key("end_s").value(f.fault.end_s);
        j.key("with_push").value(f.with_push);
        j.key("stopped").value(f.stopped).key("latency_s").value(f.latency_s);
        j.key("stop_step").value(f.stop_step).key("reason").value(f.reason);
        j.key("reason_names_fault").value(f.reason_names_fault);
        j.key("stopped_in_window").value(f.stopped_in_window);
        j.key("stopped_by_push_end").value(f.stopped_by_push_end);
        j.end_object();
      }
      j.end_array();
      j.end_object();
      std::printf("%s\n", j.str().c_str());
    } else {
      std::printf("cabinet_door --faults, seed %llu: faults on the F/T samples in step 1\n", seed);
      for (const auto& f : ft) {
        std::printf("  %-10s axis %d at %.3f s%s: %s after %.1f ms in %s: %s\n",
                    std::string(fs::sim::to_string(f.fault.kind)).c_str(), f.fault.joint,
                    f.fault.start_s, f.with_push ? " + 30 N push" : "",
                    f.stopped ? "stop" : "NOT STOPPED", 1e3 * f.latency_s, f.stop_step.c_str(),
                    f.reason.c_str());
      }
      std::printf(
          "%d of %zu trials stopped inside the fault window; %d of %d reasons name the fault; %d "
          "of %d pushes during a fault met a stop by their end\n",
          stopped, ft.size(), named, fs::sim::fault_kind_count, pushes_stopped,
          fs::sim::fault_kind_count);
    }
    return stopped == static_cast<int>(ft.size()) ? 0 : 1;
  }
  const bool tty = isatty(fileno(stderr)) != 0;
  door_demo::TrialOptions options;
  options.push_doors = push;
  options.knob_latches = knob;
  if (trials > 0) {
    const auto mc = door_demo::run_monte_carlo(
        seed, static_cast<int>(trials), options, [tty](int done, int total) {
          if (tty) {
            std::fprintf(stderr, "\r  trials ... %d / %d", done, total);
          } else if (done == total) {
            std::fprintf(stderr, "  trials ... %d / %d done\n", done, total);
          }
          std::fflush(stderr);
        });
    if (tty) {
      std::fputc('\n', stderr);
    }
    if (json) {
      std::printf("%s\n", mc_json(mc).c_str());
    } else {
      std::printf(
          "%d trials: success %.1f %%; hinge error (prior fit, end of step 4) median %.1f mm, p95 "
          "%.1f mm; free Hyper fit on the same arcs median %.1f mm, p95 %.1f mm; largest force "
          "%.2f N (limit %.2f N, overshoot %.2f N); %d parked again; %.1f s\n",
          mc.trials, 100.0 * mc.success_rate, 1e3 * mc.hinge_median, 1e3 * mc.hinge_p95,
          1e3 * mc.hyper_median, 1e3 * mc.hyper_p95, mc.max_force, lbf4, mc.max_overshoot,
          mc.reparked, mc.seconds);
      for (const auto& f : mc.failures) {
        std::printf("  failure: seed %llu, step %s: %s\n", static_cast<unsigned long long>(f.seed),
                    f.step.c_str(), f.reason.c_str());
      }
    }
    return 0;
  }
  options.seed = seed;
  options.log = !csv_dir.empty() || !plot_dir.empty();
  std::fprintf(stderr, "  cabinet seed %llu ...\n", seed);
  const auto r = door_demo::run_trial(options);
  if (!csv_dir.empty() && !write_csv(r, csv_dir)) {
    std::fprintf(stderr, "cabinet_door: cannot write the CSV files into %s\n", csv_dir.c_str());
    return 1;
  }
  if (!plot_dir.empty()) {
    const std::string notice = write_plots(r, plot_dir);
    if (!notice.empty()) {
      std::fprintf(stderr, "cabinet_door: %s\n", notice.c_str());
    }
  }
  if (json) {
    std::printf("%s\n", single_json(r).c_str());
  } else {
    text_report(r);
  }
  return 0;
}
