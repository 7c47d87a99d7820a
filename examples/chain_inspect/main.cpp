// chain_inspect: the flange pose, the flange Jacobian and the gravity torques of an arm at one
// joint configuration, all in the robot's base frame (frame 0 of its D-H table).
//
//   chain_inspect --robot rrc_k1207i --q-deg -90,90,0,-90,0,-90,0 [--gravity -9.80665,0,0] [--json]
//
// --gravity is given in the base frame [m/s^2]; without it the robot's documented mounting is
// used. Gravity torques are the holding (actuator) torques, tau = g(q) of
// M(q) qdd + C(q, qd) qd + g(q) = tau. Bad input (unknown robot or flag, a flag given twice, an
// empty value, wrong number of values, something that is not a finite number, a joint angle
// beyond one full turn, a result that is not finite) prints one line on stderr, with control
// characters of echoed arguments escaped, and exits with code 2. A joint angle within one turn
// but outside the robot's joint limits is computed, with one warning line per joint on stderr.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>

namespace fs = forcesense;

namespace {

constexpr int usage_error = 2;

constexpr const char* usage =
    "usage: chain_inspect --robot rrc_k1207i|schunk_lwa3|franka_panda --q-deg q1,q2,...\n"
    "                     [--gravity gx,gy,gz] [--json]\n"
    "\n"
    "  --q-deg    joint angles [deg], one per joint. An angle outside the robot's joint limits\n"
    "             is computed (you may be inspecting a pose on purpose) with a warning on\n"
    "             stderr; an angle beyond one full turn (|q| > 360 deg) is refused (exit 2):\n"
    "             no joint of these robots turns that far, so it is a typo or radians/degrees\n"
    "             mix-up, and a pose from it would look plausible and be wrong.\n"
    "  --gravity  gravity in the base frame [m/s^2]; default: the robot's documented mounting.\n"
    "  --json     machine-readable output on stdout (never NaN or Inf: a result that is not\n"
    "             finite, e.g. torques overflowing for an absurd gravity, exits with code 2).\n"
    "Each flag may be given once. Bad input: one line on stderr, exit code 2.\n";

/// Largest joint angle accepted [deg]: one full turn (see the usage text).
constexpr double max_abs_angle_deg = 360.0;

struct Options {
  std::string robot;
  std::string q_deg;                   // comma-separated joint angles [deg], as typed
  std::optional<std::string> gravity;  // comma-separated [m/s^2] in the base frame
  bool json = false;
};

/// `text` with control characters and DEL escaped (\n, \t, \r, \xHH), so that a message that
/// echoes a user's argument stays on one line and shows what was typed.
std::string printable(std::string_view text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20 || u == 0x7f) {
      constexpr const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 0xf];
    } else {
      out += c;
    }
  }
  return out;
}

/// Splits "a,b,c" and parses every field as a finite double; `what` names the flag in messages.
fs::Expected<std::vector<double>> parse_list(std::string_view text,
                                             std::string_view what,
                                             std::size_t expected) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string_view field = text.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
    if (ec == std::errc::result_out_of_range) {
      return fs::make_error(fs::Errc::out_of_range,
                            std::string(what) + ": '" + printable(field) + "' is out of range");
    }
    if (field.empty() || ec != std::errc() || end != field.data() + field.size()) {
      return fs::make_error(fs::Errc::parse_error,
                            std::string(what) + ": '" + printable(field) + "' is not a number");
    }
    if (!std::isfinite(v)) {
      return fs::make_error(fs::Errc::not_finite, std::string(what) + ": '" + printable(field) +
                                                      "' is not finite (NaN or Inf)");
    }
    values.push_back(v);
    if (comma == std::string_view::npos) {
      break;
    }
    start = comma + 1;
  }
  if (values.size() != expected) {
    return fs::make_error(fs::Errc::invalid_argument,
                          std::string(what) + ": expected " + std::to_string(expected) +
                              " values, got " + std::to_string(values.size()));
  }
  return values;
}

fs::Expected<Options> parse_options(int argc, char** argv) {
  Options o;
  bool seen_robot = false;
  bool seen_q = false;
  bool seen_json = false;
  const auto twice = [](std::string_view flag) {
    return fs::make_error(fs::Errc::invalid_argument,
                          std::string(flag) + " is given twice (each flag may be given once)");
  };
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--json") {
      if (seen_json) {
        return twice(arg);
      }
      seen_json = true;
      o.json = true;
      continue;
    }
    if (arg != "--robot" && arg != "--q-deg" && arg != "--gravity") {
      return fs::make_error(fs::Errc::invalid_argument, "unknown option '" + printable(arg) + "'");
    }
    if (i + 1 >= argc) {
      return fs::make_error(fs::Errc::invalid_argument, std::string(arg) + " needs a value");
    }
    const std::string value = argv[++i];
    if (value.empty()) {
      return fs::make_error(fs::Errc::invalid_argument,
                            std::string(arg) + " has an empty value (leave the flag out instead)");
    }
    if (arg == "--robot") {
      if (seen_robot) {
        return twice(arg);
      }
      seen_robot = true;
      o.robot = value;
    } else if (arg == "--q-deg") {
      if (seen_q) {
        return twice(arg);
      }
      seen_q = true;
      o.q_deg = value;
    } else {
      if (o.gravity) {
        return twice(arg);
      }
      o.gravity = value;
    }
  }
  if (o.robot.empty() || o.q_deg.empty()) {
    return fs::make_error(fs::Errc::invalid_argument, "--robot and --q-deg are required");
  }
  return o;
}

/// Round-off residue such as 6e-17 prints as 0 rather than -0.000000 in the text output.
double tidy(double v) {
  return std::abs(v) < 1e-12 ? 0.0 : v;
}

void print_matrix(const char* title, const Eigen::MatrixXd& m) {
  std::printf("%s\n", title);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      std::printf(" %10.6f", tidy(m(r, c)));
    }
    std::printf("\n");
  }
}

void print_json_array(const Eigen::VectorXd& v) {
  std::printf("[");
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    std::printf("%s%.17g", i == 0 ? "" : ", ", v(i));
  }
  std::printf("]");
}

void print_json_vector(const char* key, const Eigen::VectorXd& v) {
  std::printf("  \"%s\": ", key);
  print_json_array(v);
  std::printf(",\n");
}

void print_json_matrix(const char* key, const Eigen::MatrixXd& m) {
  std::printf("  \"%s\": [", key);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    std::printf("%s", r == 0 ? "" : ", ");
    print_json_array(m.row(r).transpose());
  }
  std::printf("],\n");
}

/// Everything for one robot type: parse the numbers, compute, print.
template <class Robot>
int inspect(const Options& o) {
  using Arm = fs::Chain<Robot>;
  const auto q_deg = parse_list(o.q_deg, "--q-deg", static_cast<std::size_t>(Arm::dof));
  if (!q_deg) {
    std::fprintf(stderr, "chain_inspect: %s\n", q_deg.error().message.c_str());
    return usage_error;
  }
  for (int i = 0; i < Arm::dof; ++i) {
    const double a = (*q_deg)[static_cast<std::size_t>(i)];
    if (!(std::abs(a) <= max_abs_angle_deg)) {
      std::fprintf(stderr,
                   "chain_inspect: --q-deg: joint %d at %.6g deg is beyond one full turn "
                   "(|q| <= %g deg): not a joint angle of this robot\n",
                   i + 1, a, max_abs_angle_deg);
      return usage_error;
    }
  }
  fs::Vector3 g = Arm::gravity_base();
  if (o.gravity) {
    const auto gv = parse_list(*o.gravity, "--gravity", 3);
    if (!gv) {
      std::fprintf(stderr, "chain_inspect: %s\n", gv.error().message.c_str());
      return usage_error;
    }
    g = fs::Vector3((*gv)[0], (*gv)[1], (*gv)[2]);
  }

  typename Arm::JointVector q;
  for (int i = 0; i < Arm::dof; ++i) {
    q(i) = fs::units::from_deg((*q_deg)[static_cast<std::size_t>(i)]);
    const fs::JointLimits& lim = Robot::limits[static_cast<std::size_t>(i)];
    if (q(i) < lim.lower || q(i) > lim.upper) {
      std::fprintf(stderr,
                   "chain_inspect: warning: joint %d at %.6g deg is outside the joint limits "
                   "[%.6g, %.6g] deg of %s (computed anyway)\n",
                   i + 1, (*q_deg)[static_cast<std::size_t>(i)], fs::units::to_deg(lim.lower),
                   fs::units::to_deg(lim.upper), std::string(Robot::name).c_str());
    }
  }
  fs::ChainState<Arm> state;  // mount and tool are identity: everything in base frame 0
  if (!state.update(q)) {
    std::fprintf(stderr, "chain_inspect: joint angles are not finite\n");
    return usage_error;
  }
  const fs::Isometry3 T_base_flange = fs::forward_kinematics(state, Arm::flange);
  typename Arm::Jacobian J;  // rows: linear velocity of the flange origin, then angular
  const bool jacobian_ok =
      fs::jacobian(state, Arm::flange, fs::Vector3::Zero(), J, fs::Frame::base);
  typename Arm::JointVector tau;  // holding torques [N m]
  const bool gravity_ok = fs::gravity_torques(state, g, fs::Payload{}, tau);
  if (!T_base_flange.matrix().allFinite() || !jacobian_ok || !J.allFinite()) {
    std::fprintf(stderr, "chain_inspect: the flange pose or Jacobian is not finite\n");
    return usage_error;
  }
  if (!gravity_ok || !tau.allFinite()) {
    std::fprintf(stderr,
                 "chain_inspect: --gravity: the gravity torques overflow (not finite) for "
                 "gravity (%.6g, %.6g, %.6g) m/s^2\n",
                 g.x(), g.y(), g.z());
    return usage_error;
  }

  if (o.json) {
    std::printf("{\n  \"robot\": \"%s\",\n", std::string(Robot::name).c_str());
    print_json_vector("q_rad", q);
    print_json_vector("gravity_base", g);
    print_json_matrix("flange_pose", T_base_flange.matrix());
    print_json_matrix("jacobian", J);
    std::printf("  \"gravity_torque_nm\": ");
    print_json_array(tau);
    std::printf("\n}\n");
    return 0;
  }
  std::printf("%s at q = [%s] deg, gravity (%g, %g, %g) m/s^2 in the base frame\n",
              std::string(Robot::name).c_str(), o.q_deg.c_str(), g.x(), g.y(), g.z());
  print_matrix("flange pose T_base_flange (translation in m):", T_base_flange.matrix());
  print_matrix("flange Jacobian (rows vx vy vz [m/s per rad/s], wx wy wz [rad/s per rad/s]):", J);
  std::printf("gravity holding torques:\n");
  for (int i = 0; i < Arm::dof; ++i) {
    std::printf("  joint %d: %10.4f N m  %10.3f in lbf\n", i + 1, tidy(tau(i)),
                tidy(fs::units::to_inlbf(tau(i))));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::string_view(argv[1]) == "--help" || std::string_view(argv[1]) == "-h")) {
    std::fputs(usage, stdout);
    return 0;
  }
  const auto options = parse_options(argc, argv);
  if (!options) {
    std::fprintf(stderr, "chain_inspect: %s (try --help)\n", options.error().message.c_str());
    return usage_error;
  }
  const std::string& robot = options->robot;
  if (robot == fs::robots::RrcK1207i::name) {
    return inspect<fs::robots::RrcK1207i>(*options);
  }
  if (robot == fs::robots::SchunkLwa3::name) {
    return inspect<fs::robots::SchunkLwa3>(*options);
  }
  if (robot == fs::robots::FrankaPanda::name) {
    return inspect<fs::robots::FrankaPanda>(*options);
  }
  std::fprintf(stderr,
               "chain_inspect: unknown robot '%s' (rrc_k1207i, schunk_lwa3, franka_panda)\n",
               printable(robot).c_str());
  return usage_error;
}
