// The demo's outputs (report.hpp).
#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <forcesense/core/units.hpp>
#include <forcesense/safety/verdict.hpp>

#include "gnuplot.hpp"
#include "json.hpp"

namespace rrc_demo {

namespace fs = forcesense;

namespace {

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
    add(s, "%8.2f",
        fs::units::from_inlbf(sim::Thesis::table_6_4[static_cast<std::size_t>(i)].max_error_inlbf));
  }
  std::string acc_joints;
  for (int i = 0; i < 6; ++i) {
    if (fm.accelerating(i) >= fm.cruise(i) && fm.accelerating(i) > fm.rest(i)) {
      acc_joints += (acc_joints.empty() ? "" : ", ") + std::to_string(i + 1);
    }
  }
  add(s,
      "\n   Largest while accelerating for joints %s (thesis Figure 6-17); at rest only the "
      "sensor\n"
      "   noise remains. Inertia, Coriolis and friction are outside the quasi-static model;\n"
      "   friction keeps the error high at constant speed too.\n\n",
      acc_joints.empty() ? "none" : acc_joints.c_str());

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
    t64_err(i) =
        fs::units::from_inlbf(sim::Thesis::table_6_4[static_cast<std::size_t>(i)].max_error_inlbf);
    t64_thr(i) =
        fs::units::from_inlbf(sim::Thesis::table_6_4[static_cast<std::size_t>(i)].threshold_inlbf);
  }
  row("largest error", tu.max_error);
  row("Table 6-4 largest error", t64_err);
  char name[64];
  std::snprintf(name, sizeof name, "whole log max x %.2f (used)", tu.margin);
  row(name, tu.thesis_method);
  std::snprintf(name, sizeof name, "quantile, rate %.3g", tu.quantile_rate);
  row(name, tu.quantile);
  row("Table 6-4 threshold", t64_thr);
  std::snprintf(name, sizeof name, "band at rest x %.1f (best)", tu.band_margin);
  row(name, tu.band.threshold);
  row("band per rad/s", tu.band.velocity_gain);
  row("band per rad/s^2", tu.band.acceleration_gain);
  add(s,
      "  N m\n   held-back false-alarm rate per data point: largest error of the fit part %.4f, "
      "quantile "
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
  add(s,
      "   thesis: 'did not exceed 1 lbf' (%.2f N). Not reproduced: even with Table 6-4's own\n"
      "   thresholds the best of x, y, z needs %.1f N (%.1f lbf) here, because twice a wrist\n"
      "   threshold (2 x 1.13 N m) over the flange's lever arm about the wrist axes (at most\n"
      "   ~0.24 m) is already ~10 N; 1 lbf could only be sure with thresholds ~10x lower or\n"
      "   without the factor 2. The worst direction is far larger: a force nearly along a line\n"
      "   through the joint axes gives each joint only a small lever arm.\n\n",
      fs::units::from_lbf(1.0), std::min({dt.table_6_4_x, dt.table_6_4_y, dt.table_6_4_z}),
      fs::units::to_lbf(std::min({dt.table_6_4_x, dt.table_6_4_y, dt.table_6_4_z})));

  add(s,
      "6. Fault run (faults injected on the sensor stream while the arm moves; with each, one\n"
      "   collision starting inside its window and one shortly after it)\n");
  int stopped = 0;
  int lost = 0;
  for (const auto& f : r.faults) {
    stopped += f.stopped ? 1 : 0;
    lost += f.lost();
    add(s, "   %-10s joint %d at %7.2f s for %.2f s: %s",
        std::string(sim::to_string(f.fault.kind)).c_str(), f.fault.joint, f.fault.start_s,
        f.fault.end_s - f.fault.start_s, f.stopped ? "stop" : "NOT STOPPED");
    if (f.stopped) {
      add(s, " (%s after %.2f s)", f.verdict.c_str(), f.latency_s);
    }
    if (f.ok_on_faulty > 0) {
      add(s, "; %d ok data points from faulty samples before the stop",
          f.ok_on_faulty - f.ok_after_stop);
    }
    if (f.ok_after_stop > 0) {
      add(s, "; %d AFTER it", f.ok_after_stop);
    }
    add(s, "\n");
    if (f.during >= 0) {
      const auto& c = r.fault_collisions[static_cast<std::size_t>(f.during)];
      add(s, "     collision during (link %d, %.0f N at %.2f s): %s", c.body, c.force.norm(),
          c.start_s, f.during_stopped ? "stop" : "LOST");
      if (f.during_stopped) {
        add(s, " (%s after %.2f s)", f.during_verdict.c_str(), f.during_latency_s);
      }
    }
    if (f.after >= 0) {
      const auto& c = r.fault_collisions[static_cast<std::size_t>(f.after)];
      add(s, "; after (link %d, %.0f N at %.2f s): %s", c.body, c.force.norm(), c.start_s,
          f.after_detected ? (f.after_held ? "held (still stopped)" : "detected") : "LOST");
      if (f.after_detected) {
        add(s, " (after %.2f s)", f.after_latency_s);
      }
    }
    add(s, "\n");
  }
  add(s,
      "   kind        injected  stopped  latency max  ok after stop  during: stopped  after: "
      "detected  lost\n");
  for (const auto& k : summarise(r.faults)) {
    add(s, "   %-10s  %8d  %7d  %9.2f s  %13d  %7d: %7d  %6d: %8d  %4d\n",
        std::string(sim::to_string(k.kind)).c_str(), k.injected, k.stopped, k.latency_max_s,
        k.ok_after_stop, k.during, k.during_stopped, k.after, k.after_detected, k.lost);
  }
  add(s, "   %d of %zu faults stopped the arm; %d of %zu collisions lost\n\n", stopped,
      r.faults.size(), lost, r.fault_collisions.size());
  add(s, "run time %.1f s\n", r.wall_time_s);
  return s;
}

std::string json_report(const Result& r) {
  JsonWriter w;
  w.begin_object();
  w.key("seed").value(static_cast<unsigned long long>(r.seed));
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
  const auto& tu = r.tuning;
  w.key("tuning").begin_object();
  w.key("data_points").value(static_cast<int>(tu.points));
  w.key("largest_error_nm");
  joint_vector(w, tu.max_error);
  w.key("margin").value(tu.margin);
  w.key("max_error_thresholds_nm");
  joint_vector(w, tu.thesis_method);
  w.key("quantile_rate").value(tu.quantile_rate);
  w.key("quantile_thresholds_nm");
  joint_vector(w, tu.quantile);
  w.key("table_6_4_thresholds_nm");
  joint_vector(w, r.thresholds_thesis);
  w.key("band_threshold_nm");
  joint_vector(w, tu.band.threshold);
  w.key("band_velocity_gain_nm_per_rad_s");
  joint_vector(w, tu.band.velocity_gain);
  w.key("band_acceleration_gain_nm_per_rad_s2");
  joint_vector(w, tu.band.acceleration_gain);
  w.key("held_back_rate_max_error").value(tu.rate_held_back_max);
  w.key("held_back_rate_quantile").value(tu.rate_held_back_quantile);
  w.key("held_back_rate_band").value(tu.rate_held_back_band);
  w.key("check_duration_s").value(tu.check_duration_s);
  w.key("check_false_alarms_thesis").value(tu.check_false_alarms_thesis);
  w.key("check_false_alarms_best").value(tu.check_false_alarms_best);
  w.end_object();
  const auto detector = [&](const DetectorOutcome& d) {
    w.key("collisions_injected").value(d.injected);
    w.key("collisions_detected").value(d.detected);
    w.key("missed").begin_array();
    for (const auto& m : d.missed) {
      w.begin_object();
      w.key("event").value(m.event);
      w.key("body").value(m.body);
      w.key("force_n").value(m.force_n);
      w.key("duration_s").value(m.duration_s);
      w.key("undetected_limit_n").value(m.undetectable_n);
      w.key("moving").value(m.moving);
      w.key("reason").value(m.reason);
      w.end_object();
    }
    w.end_array();
    w.key("false_alarms").value(d.false_alarms);
    w.key("false_alarms_per_minute").value(d.false_alarms_per_minute);
    w.key("latency_s").begin_object();
    w.key("median").value(d.latency_median_s);
    w.key("max").value(d.latency_max_s);
    w.end_object();
    w.key("promised").value(d.eligible);
    w.key("promised_detected").value(d.eligible_detected);
  };
  if (!r.detectors.empty()) {
    detector(r.detectors.front());  // the thesis' detector at the top level
  }
  w.key("detectors").begin_array();
  for (const auto& d : r.detectors) {
    w.begin_object();
    w.key("name").value(d.name);
    w.key("description").value(d.why);
    detector(d);
    w.end_object();
  }
  w.end_array();
  w.key("collisions").begin_array();
  for (const auto& c : r.collisions) {
    w.begin_object();
    w.key("start_s").value(c.start_s);
    w.key("end_s").value(c.end_s);
    w.key("body").value(c.body);
    w.key("point_m")
        .begin_array()
        .value(c.point.x())
        .value(c.point.y())
        .value(c.point.z())
        .end_array();
    w.key("force_n")
        .begin_array()
        .value(c.force.x())
        .value(c.force.y())
        .value(c.force.z())
        .end_array();
    w.end_object();
  }
  w.end_array();
  const auto& dt = r.detectability;
  w.key("detectability").begin_object();
  w.key("q_rad");
  joint_vector(w, dt.q);
  w.key("thresholds_nm");
  joint_vector(w, dt.thresholds);
  w.key("point").value("flange origin, force along base axes, factor 2");
  w.key("max_undetected_force_n").begin_object();
  w.key("x").value(dt.x).key("y").value(dt.y).key("z").value(dt.z).key("worst").value(dt.worst);
  w.end_object();
  w.key("worst_median_n").value(dt.worst_median);
  w.key("worst_direction")
      .begin_array()
      .value(dt.worst_direction.x())
      .value(dt.worst_direction.y())
      .value(dt.worst_direction.z())
      .end_array();
  w.key("limiting_joint").value(dt.limiting_joint);
  w.key("table_6_4_at_that_pose_n").begin_object();
  w.key("x")
      .value(dt.table_6_4_x)
      .key("y")
      .value(dt.table_6_4_y)
      .key("z")
      .value(dt.table_6_4_z)
      .key("worst")
      .value(dt.table_6_4_worst);
  w.end_object();
  w.key("map").begin_array();
  for (const auto& p : dt.map) {
    w.begin_object();
    w.key("body").value(p.body);
    w.key("point_base_m")
        .begin_array()
        .value(p.point_base.x())
        .value(p.point_base.y())
        .value(p.point_base.z())
        .end_array();
    w.key("worst_n").value(p.worst.force_n);
    w.end_object();
  }
  w.end_array();
  w.end_object();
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
    w.key("ok_data_points_from_faulty_samples").value(f.ok_on_faulty);
    w.key("ok_data_points_from_faulty_samples_after_stop").value(f.ok_after_stop);
    const auto collision = [&](const char* name, int index, bool covered, const char* covered_key,
                               double latency) {
      w.key(name);
      if (index < 0) {
        w.null();
        return;
      }
      const auto& c = r.fault_collisions[static_cast<std::size_t>(index)];
      w.begin_object();
      w.key("index").value(index);
      w.key("start_s").value(c.start_s);
      w.key("end_s").value(c.end_s);
      w.key("body").value(c.body);
      w.key("force_n").value(c.force.norm());
      w.key(covered_key).value(covered);
      w.key("latency_s").value(covered ? latency : std::nan(""));
      w.end_object();
    };
    collision("collision_during", f.during, f.during_stopped, "stopped", f.during_latency_s);
    if (f.during >= 0) {
      w.key("collision_during_verdict").value(f.during_verdict);
      w.key("collision_during_ok_from_faulty_samples").value(f.during_ok_on_faulty);
    }
    collision("collision_after", f.after, f.after_detected, "detected", f.after_latency_s);
    if (f.after >= 0) {
      w.key("collision_after_held").value(f.after_held);
    }
    w.key("collisions_lost").value(f.lost());
    w.end_object();
  }
  w.end_array();
  int lost = 0;
  for (const auto& f : r.faults) {
    lost += f.lost();
  }
  w.key("fault_collisions_injected").value(static_cast<int>(r.fault_collisions.size()));
  w.key("fault_collisions_lost").value(lost);
  w.key("fault_kinds").begin_array();
  for (const auto& k : summarise(r.faults)) {
    w.begin_object();
    w.key("kind").value(sim::to_string(k.kind));
    w.key("injected").value(k.injected);
    w.key("stopped").value(k.stopped);
    w.key("latency_max_s").value(k.latency_max_s);
    w.key("ok_after_stop").value(k.ok_after_stop);
    w.key("collisions_during").value(k.during);
    w.key("collisions_during_stopped").value(k.during_stopped);
    w.key("collisions_after").value(k.after);
    w.key("collisions_after_detected").value(k.after_detected);
    w.key("lost").value(k.lost);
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

namespace {

bool write_log(const std::vector<LogRow>& log, const std::string& path, double t0, double t1) {
  std::ofstream f(path);
  if (!f) {
    return false;
  }
  for (const auto& row : log) {
    if (row.t < t0 || row.t > t1) {
      continue;
    }
    f << row.t;
    for (int i = 0; i < 6; ++i) {
      f << ' ' << row.measured(i) << ' ' << row.model(i) << ' ' << row.band(i);
    }
    f << '\n';
  }
  return true;
}

// Measured and modelled torque per joint with the band, true collisions shaded, detections as
// vertical lines (thesis Figures 6-17 and 6-18).
std::string torque_plot(const std::string& data,
                        const std::string& png,
                        const std::string& title,
                        const std::vector<double>& alarms,
                        const std::vector<sim::Collision>& truth,
                        double t0,
                        double t1) {
  std::string g;
  add(g, "reset\nset terminal pngcairo size 1000,1300 font 'sans,9'\nset output '%s'\n",
      png.c_str());
  add(g, "set multiplot layout 6,1 title '%s'\nset xrange [%g:%g]\nset grid\nset key top left\n",
      title.c_str(), t0, t1);
  for (const double a : alarms) {
    if (a >= t0 && a <= t1) {
      add(g, "set arrow from %.4f, graph 0 to %.4f, graph 1 nohead lc rgb '#d62728' lw 1.5\n", a,
          a);
    }
  }
  int obj = 1;
  for (const auto& c : truth) {
    if (c.end_s >= t0 && c.start_s <= t1) {
      add(g,
          "set object %d rect from %.4f, graph 0 to %.4f, graph 1 fc rgb '#ff7f0e' fs solid 0.3 "
          "noborder behind\n",
          obj++, c.start_s, c.end_s);
    }
  }
  for (int i = 0; i < 6; ++i) {
    const int m = 2 + 3 * i;
    add(g, "set ylabel 'joint %d [N m]'\n", i + 1);
    add(g, "%s", i == 5 ? "set xlabel 'time [s]'\n" : "unset xlabel\n");
    add(g,
        "plot '%s' u 1:($%d-$%d):($%d+$%d) w filledcurves fs solid 0.2 noborder "
        "lc rgb '#1f77b4' t %s, '' u 1:%d w l lw 1.2 lc rgb '#1f77b4' t %s, "
        "'' u 1:%d w l lw 1 lc rgb 'black' t %s\n",
        data.c_str(), m + 1, m + 2, m + 1, m + 2, i == 0 ? "'model +- band'" : "''", m + 1,
        i == 0 ? "'model'" : "''", m, i == 0 ? "'measured'" : "''");
  }
  add(g, "unset multiplot\n");
  return g;
}

}  // namespace

std::string write_plots(const Result& r, const std::string& dir) {
  if (std::string notice = prepare_plots(dir); !notice.empty()) {
    return notice;
  }
  // The first minute of each run.
  const double t0 = 0.0;
  const double t1 = 60.0;
  const std::string data = dir + "/collision_run_plot.dat";
  const std::string free_data = dir + "/free_motion_plot.dat";
  if (!write_log(r.collision_log, data, t0, t1) || !write_log(r.free_log, free_data, t0, t1)) {
    return "cannot write the plot data into " + dir;
  }
  std::string g;
  g += torque_plot(free_data, dir + "/free_motion.png",
                   "Free motion: measured vs quasi-static model, thesis detector band", {}, {}, t0,
                   t1);
  const std::vector<double> alarms =
      r.detectors.empty() ? std::vector<double>{} : r.detectors.front().alarms_s;
  g += torque_plot(data, dir + "/collision_run.png",
                   "Collision run, thesis detector: true collisions (shaded), detections (red)",
                   alarms, r.collisions, t0, t1);
  // Detectability along the links at the worst pose.
  const std::string map_data = dir + "/detectability_map.dat";
  {
    std::ofstream f(map_data);
    double s = 0.0;
    fs::Vector3 prev =
        r.detectability.map.empty() ? fs::Vector3::Zero() : r.detectability.map.front().point_base;
    for (const auto& p : r.detectability.map) {
      s += (p.point_base - prev).norm();
      prev = p.point_base;
      f << s << ' ' << (std::isfinite(p.worst.force_n) ? p.worst.force_n : 1e5) << ' ' << p.body
        << '\n';
    }
  }
  add(g, "reset\nset terminal pngcairo size 900,500 font 'sans,10'\n");
  add(g, "set output '%s/detectability.png'\n", dir.c_str());
  add(g,
      "set logscale y\nset grid\nset xlabel 'distance along the links from the shoulder [m]'\n"
      "set ylabel 'largest undetected force, worst direction [N]'\n"
      "set title 'Detectability along the links at the worst pose (2 x thresholds; 1e5: none)'\n"
      "plot '%s' u 1:2:3 w lp pt 7 ps 0.8 lc variable t 'body (colour)', %g w l dt 2 "
      "lc rgb 'black' t '1 lbf'\n",
      map_data.c_str(), fs::units::from_lbf(1.0));
  return render_plots(dir, g);
}

}  // namespace rrc_demo
