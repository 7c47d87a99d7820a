// The demo's outputs (report.hpp).
#include "report.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <forcesense/core/units.hpp>
#include <forcesense/safety/verdict.hpp>

#include "json.hpp"

namespace rrc_demo {

namespace fs = forcesense;

namespace {

[[gnu::format(printf, 2, 3)]] void add(std::string& s, const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  s += buf;
}

void joint_vector(JsonWriter& w, const JointVector& v, int n = 7) {
  w.begin_array();
  for (int i = 0; i < n; ++i) {
    w.value(v(i));
  }
  w.end_array();
}

}  // namespace

std::string text_report(const Result& r) {
  std::string s;
  add(s, "forcesense: the thesis' collision-detection demonstration on a simulated RRC K1207i\n");
  add(s, "(seed %llu; base axis horizontal, gravity along -x0; 50 Hz joint torque sensors)\n\n",
      static_cast<unsigned long long>(r.seed));

  add(s, "1. Calibration (torque = gain * counts + offset, thesis eq. 5-1)\n");
  add(s,
      "   gains: 1 kg bottle 4.8 in from joint 6, empty bottle first; offsets: constant-speed\n"
      "   sweeps both ways (full turn for 1, 3, 5; extremum + 90 deg for 2, 4, 6), friction\n"
      "   cancelled by averaging the two directions; LS: joint least-squares over the sweeps.\n");
  add(s,
      "   joint  gain true  gain est   err %%  | offset true  est      err N m | friction | LS "
      "gain err %%  LS off err | trusted\n");
  for (const auto& c : r.calibration) {
    if (c.joint == 7) {
      add(s, "   7      (not calibrated or monitored, as in the thesis)\n");
      continue;
    }
    add(s,
        "   %d      %8.5f   %8.5f  %6.3f  | %8.3f   %8.3f  %7.3f  | %6.2f   | %7.3f       %7.3f    "
        "| %s\n",
        c.joint, c.gain_true, c.gain_est, 100.0 * (c.gain_est / c.gain_true - 1.0), c.offset_true,
        c.offset_est, c.offset_est - c.offset_true, c.friction_est,
        100.0 * (c.ls_gain / c.gain_true - 1.0), c.ls_offset - c.offset_true,
        c.trusted() ? "yes" : "NO");
  }
  for (const auto& c : r.calibration) {
    if (!c.message.empty()) {
      add(s, "   joint %d: %s\n", c.joint, c.message.c_str());
    }
  }
  add(s, "   (gains in N m per count, offsets and friction in N m)\n\n");

  add(s, "2. Model validation (quasi-static gravity model vs calibrated readings at rest)\n");
  for (const auto& m : r.model_check) {
    add(s, "   %s, q = [", m.name.c_str());
    for (int i = 0; i < 7; ++i) {
      add(s, "%s%.0f", i ? ", " : "", fs::units::to_deg(m.q(i)));
    }
    add(s, "] deg\n   joint:     ");
    for (int i = 0; i < 6; ++i) {
      add(s, "%9d", i + 1);
    }
    add(s, "\n   model:     ");
    for (int i = 0; i < 6; ++i) {
      add(s, "%9.2f", m.model(i));
    }
    add(s, "\n   measured:  ");
    for (int i = 0; i < 6; ++i) {
      add(s, "%9.2f", m.measured(i));
    }
    add(s, "  N m\n");
  }
  const auto& fm = r.free_motion;
  add(s, "   free motion (%.0f s of random moves): largest |measured - model| [N m]\n",
      fm.duration_s);
  add(s, "   joint:        ");
  for (int i = 0; i < 6; ++i) {
    add(s, "%8d", i + 1);
  }
  add(s, "\n   at rest:      ");
  for (int i = 0; i < 6; ++i) {
    add(s, "%8.2f", fm.rest(i));
  }
  add(s, "\n   cruising:     ");
  for (int i = 0; i < 6; ++i) {
    add(s, "%8.2f", fm.cruise(i));
  }
  add(s, "\n   accelerating: ");
  for (int i = 0; i < 6; ++i) {
    add(s, "%8.2f", fm.accelerating(i));
  }
  add(s, "\n   Table 6-4:    ");
  for (int i = 0; i < 6; ++i) {
    add(s, "%8.2f", fs::units::from_inlbf(sim::table_6_4[static_cast<std::size_t>(i)][0]));
  }
  add(s,
      "\n   The error is largest while accelerating (thesis Figure 6-17): inertia, Coriolis and\n"
      "   friction are outside the quasi-static model.\n\n");

  const auto& tu = r.tuning;
  add(s, "3. Thresholds from free motion (%zu data points of 10 samples; %s held back)\n",
      tu.points, tu.held_back.c_str());
  if (!tu.error.empty()) {
    add(s, "   tuning refused: %s\n", tu.error.c_str());
  }
  add(s, "   joint:                    ");
  for (int i = 0; i < 6; ++i) {
    add(s, "%8d", i + 1);
  }
  const auto row = [&](const char* name, const JointVector& v) {
    add(s, "\n   %-26s", name);
    for (int i = 0; i < 6; ++i) {
      add(s, "%8.2f", v(i));
    }
  };
  JointVector t64_err = JointVector::Zero();
  JointVector t64_thr = JointVector::Zero();
  for (int i = 0; i < 6; ++i) {
    t64_err(i) = fs::units::from_inlbf(sim::table_6_4[static_cast<std::size_t>(i)][0]);
    t64_thr(i) = fs::units::from_inlbf(sim::table_6_4[static_cast<std::size_t>(i)][1]);
  }
  row("largest error", tu.max_error);
  row("Table 6-4 largest error", t64_err);
  char name[64];
  std::snprintf(name, sizeof name, "max error x %.2f (used)", tu.margin);
  row(name, tu.thesis_method);
  std::snprintf(name, sizeof name, "quantile, rate %.3g", tu.quantile_rate);
  row(name, tu.quantile);
  row("Table 6-4 threshold", t64_thr);
  row("band at rest (best)", tu.band.threshold);
  row("band per rad/s", tu.band.velocity_gain);
  row("band per rad/s^2", tu.band.acceleration_gain);
  add(s,
      "  N m\n   held-back false-alarm rate per data point: max error x margin %.4f, quantile "
      "%.4f, band %.4f\n",
      tu.rate_held_back_max, tu.rate_held_back_quantile, tu.rate_held_back_band);
  add(s,
      "   independent free-motion check (%.0f s): %d false alarms (thesis detector), %d (best)\n\n",
      tu.check_duration_s, tu.check_false_alarms_thesis, tu.check_false_alarms_best);

  add(s,
      "4. Collision run: %zu collisions on links 3-7, random place, direction, force, duration\n",
      r.collisions.size());
  for (const auto& d : r.detectors) {
    add(s, "   %s detector: %s\n", d.name.c_str(), d.why.c_str());
    add(s,
        "     detected %d of %d; false alarms %d (%.2f per minute); latency median %.2f s, max "
        "%.2f s\n",
        d.detected, d.injected, d.false_alarms, d.false_alarms_per_minute, d.latency_median_s,
        d.latency_max_s);
    add(s, "     promised (>= %.2f s and above the undetectable force): %d, detected %d\n", 0.45,
        d.eligible, d.eligible_detected);
    for (const auto& m : d.missed) {
      add(s,
          "     missed #%d: link %d, %.1f N for %.2f s (%s; undetectable up to %.1f N there): %s\n",
          m.event, m.body, m.force_n, m.duration_s, m.moving ? "moving" : "at rest",
          m.undetectable_n, m.reason.c_str());
    }
  }
  const auto& dt = r.detectability;
  add(s,
      "\n5. Detectability: largest force that might go undetected at the flange origin (factor "
      "2)\n");
  add(s,
      "   over the collision run's poses, with the thresholds used: x %.1f N, y %.1f N, z %.1f N,\n"
      "   worst direction %.1f N (median over poses %.1f N) along (%.2f, %.2f, %.2f), joint %d "
      "limits\n",
      dt.x, dt.y, dt.z, dt.worst, dt.worst_median, dt.worst_direction.x(), dt.worst_direction.y(),
      dt.worst_direction.z(), dt.limiting_joint);
  add(s,
      "   with Table 6-4's thresholds at that pose: x %.1f N, y %.1f N, z %.1f N, worst %.1f N\n",
      dt.table_6_4_x, dt.table_6_4_y, dt.table_6_4_z, dt.table_6_4_worst);
  add(s, "   thesis: 'did not exceed 1 lbf' (%.2f N)\n\n", fs::units::from_lbf(1.0));

  add(s, "6. Fault run (faults injected on the sensor stream while the arm moves)\n");
  int stopped = 0;
  for (const auto& f : r.faults) {
    stopped += f.stopped ? 1 : 0;
    add(s, "   %-10s joint %d at %7.2f s for %.2f s: %s",
        std::string(sim::to_string(f.fault.kind)).c_str(), f.fault.joint, f.fault.start_s,
        f.fault.end_s - f.fault.start_s, f.stopped ? "stop" : "NOT STOPPED");
    if (f.stopped) {
      add(s, " (%s after %.2f s)", f.verdict.c_str(), f.latency_s);
    }
    if (f.ok_on_faulty > 0) {
      add(s, "; %d ok data points from faulty samples before the stop", f.ok_on_faulty);
    }
    add(s, "\n");
  }
  add(s, "   %d of %zu faults stopped the arm\n\n", stopped, r.faults.size());
  add(s, "run time %.1f s\n", r.wall_time_s);
  return s;
}

std::string json_report(const Result& r) {
  JsonWriter w;
  w.begin_object();
  w.key("seed").value(static_cast<double>(r.seed));
  w.key("calibration").begin_array();
  for (const auto& c : r.calibration) {
    w.begin_object();
    w.key("joint").value(c.joint);
    w.key("gain_true").value(c.gain_true);
    if (c.joint == 7) {
      w.key("gain_est").null();
      w.key("offset_true_nm").value(c.offset_true);
      w.key("offset_est_nm").null();
      w.key("trusted").value(false);
    } else {
      w.key("gain_est").value(c.gain_est);
      w.key("offset_true_nm").value(c.offset_true);
      w.key("offset_est_nm").value(c.offset_est);
      w.key("trusted").value(c.trusted());
    }
    w.key("offset_method").value(c.offset_method);
    w.key("ls_gain").value(c.ls_gain);
    w.key("ls_offset_nm").value(c.ls_offset);
    w.key("ls_trusted").value(c.ls_trusted);
    w.end_object();
  }
  w.end_array();
  w.key("model_check").begin_array();
  for (const auto& m : r.model_check) {
    w.begin_object();
    w.key("q_rad");
    joint_vector(w, m.q);
    w.key("gravity_torque_nm");
    joint_vector(w, m.model);
    w.key("measured_torque_nm");
    joint_vector(w, m.measured);
    w.end_object();
  }
  w.end_array();
  w.key("thresholds_nm");
  joint_vector(w, r.thresholds);
  int stopped = 0;
  for (const auto& f : r.faults) {
    stopped += f.stopped ? 1 : 0;
  }
  w.key("faults_injected").value(static_cast<int>(r.faults.size()));
  w.key("faults_stopped").value(stopped);
  w.key("faults").begin_array();
  for (const auto& f : r.faults) {
    w.begin_object();
    w.key("kind").value(sim::to_string(f.fault.kind));
    w.key("joint").value(f.fault.joint);
    w.key("start_s").value(f.fault.start_s);
    w.key("end_s").value(f.fault.end_s);
    w.key("stopped").value(f.stopped);
    w.key("verdict").value(f.verdict);
    w.key("latency_s").value(f.stopped ? f.latency_s : std::nan(""));
    w.end_object();
  }
  w.end_array();
  w.end_object();
  return w.str();
}

std::string write_csv(const Result& r, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return "cannot create " + dir + ": " + ec.message();
  }
  std::ofstream f(dir + "/collision_run.csv");
  if (!f) {
    return "cannot write " + dir + "/collision_run.csv";
  }
  f << "t_s";
  for (int i = 1; i <= 7; ++i) {
    f << ",q" << i << "_rad";
  }
  for (int i = 1; i <= 7; ++i) {
    f << ",measured" << i << "_nm,model" << i << "_nm,band" << i << "_nm";
  }
  f << ",true_collision,verdict\n";
  char buf[128];
  for (const auto& row : r.collision_log) {
    std::snprintf(buf, sizeof buf, "%.17g", row.t);
    f << buf;
    for (int i = 0; i < 7; ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g", row.q(i));
      f << buf;
    }
    for (int i = 0; i < 7; ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g,%.17g,%.17g", row.measured(i), row.model(i),
                    row.band(i));
      f << buf;
    }
    f << ',' << row.collision << ',' << fs::to_string(static_cast<fs::Verdict>(row.verdict))
      << '\n';
  }
  return {};
}

std::string write_plots(const Result&, const std::string&) {
  return {};
}

}  // namespace rrc_demo
