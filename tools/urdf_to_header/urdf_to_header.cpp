// urdf_to_header: writes a forcesense robot description header (axis rows, chain/axis_link.hpp)
// for the serial chain of a URDF between two links.
//
//   urdf_to_header ROBOT.urdf BASE_LINK TIP_LINK -o HEADER [--name NAME] [--struct IDENT]
//                  [--namespace NS] [--gravity GX,GY,GZ] [--snap-angles TOL]
//
// Each moving joint (revolute, continuous, prismatic) on the path from BASE_LINK to TIP_LINK is a
// row: its origin (with every fixed joint since the previous moving joint folded in front of it)
// and its axis; link i's frame is the joint's child link frame. Fixed joints after the last moving
// joint become the flange. Masses: a link's URDF inertial, its inertia turned from the inertial
// origin's axes into the link frame; links hanging on a fixed joint are merged into the moving
// link before them (parallel-axis theorem); links before the first moving joint are fixed to the
// base and dropped. Rotation entries within 1e-15 of 0 or +-1 are written exactly, so that the
// chain folds them at compile time; --snap-angles TOL first rounds every origin's roll, pitch
// and yaw within TOL of a multiple of 90 degrees to it (for URDFs that write 1.5708 for pi/2).
//
// Exit status: 0 on success; 2 on a usage error, an unreadable or invalid URDF, a missing link,
// a tip that is not below the base, a branch between base and tip, an unsupported joint type
// (floating, planar) or a chain without moving joints; 1 when the header cannot be written.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace {

constexpr int exit_input = 2;
constexpr int exit_write = 1;

struct Options {
  std::string urdf;
  std::string base;
  std::string tip;
  std::string output;
  std::string name;
  std::string ident;
  std::string ns = "urdf_robots";
  Eigen::Vector3d gravity{0.0, 0.0, -9.80665};
  double snap = 0.0;
};

/// Mass properties in one frame: mass, CoG and inertia about the CoG.
struct Mass {
  double m = 0.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  bool has_inertia = false;
  std::vector<std::string> links;  // the URDF links merged here
};

struct Row {
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  bool revolute = true;
  std::string joint;
  std::string kind;
  std::vector<std::string> folded;  // fixed joints folded in front of it
  double lower = 0.0;
  double upper = 0.0;
  double velocity = 0.0;
  double effort = 0.0;
  Mass mass;
};

[[noreturn]] void fail(const std::string& message, int code = exit_input) {
  std::cerr << "urdf_to_header: error: " << message << "\n";
  std::exit(code);
}

void usage() {
  std::cerr << "usage: urdf_to_header ROBOT.urdf BASE_LINK TIP_LINK -o HEADER [--name NAME]\n"
               "                      [--struct IDENT] [--namespace NS] [--gravity GX,GY,GZ]\n"
               "                      [--snap-angles TOL]\n";
}

double parse_number(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v)) {
    usage();
    fail(what + " must be a finite number, got '" + text + "'");
  }
  return v;
}

Options parse_args(int argc, char** argv) {
  Options o;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&](const std::string& flag) {
      if (i + 1 >= argc) {
        usage();
        fail(flag + " needs a value");
      }
      return std::string(argv[++i]);
    };
    if (a == "-o" || a == "--output") {
      o.output = value(a);
    } else if (a == "--name") {
      o.name = value(a);
    } else if (a == "--struct") {
      o.ident = value(a);
    } else if (a == "--namespace") {
      o.ns = value(a);
    } else if (a == "--snap-angles") {
      o.snap = parse_number(value(a), "--snap-angles");
    } else if (a == "--gravity") {
      std::stringstream in(value(a));
      std::string part;
      int k = 0;
      while (std::getline(in, part, ',')) {
        if (k < 3) {
          o.gravity[k] = parse_number(part, "--gravity");
        }
        ++k;
      }
      if (k != 3) {
        usage();
        fail("--gravity takes three comma-separated numbers GX,GY,GZ [m/s^2]");
      }
    } else if (a == "-h" || a == "--help") {
      usage();
      std::exit(0);
    } else if (!a.empty() && a[0] == '-') {
      usage();
      fail("unknown option '" + a + "'");
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 3 || o.output.empty()) {
    usage();
    fail("expected ROBOT.urdf BASE_LINK TIP_LINK and -o HEADER");
  }
  o.urdf = positional[0];
  o.base = positional[1];
  o.tip = positional[2];
  return o;
}

/// Angle x rounded to the nearest multiple of pi/2 when within tol of it.
double snap_angle(double x, double tol) {
  const double k = std::round(x / (0.5 * std::numbers::pi));
  return std::abs(x - k * 0.5 * std::numbers::pi) <= tol ? k * 0.5 * std::numbers::pi : x;
}

/// Cosine and sine with multiples of pi/2 exact (as forcesense's constexpr rotations).
void exact_cos_sin(double x, double& c, double& s) {
  const double k = std::round(x / (0.5 * std::numbers::pi));
  if (std::abs(x - k * 0.5 * std::numbers::pi) < 1e-12) {
    const long n = ((static_cast<long>(k) % 4) + 4) % 4;
    const double cs[4][2] = {{1.0, 0.0}, {0.0, 1.0}, {-1.0, 0.0}, {0.0, -1.0}};
    c = cs[n][0];
    s = cs[n][1];
    return;
  }
  c = std::cos(x);
  s = std::sin(x);
}

Eigen::Matrix3d rpy_matrix(double r, double p, double y) {
  double cr, sr, cp, sp, cy, sy;
  exact_cos_sin(r, cr, sr);
  exact_cos_sin(p, cp, sp);
  exact_cos_sin(y, cy, sy);
  Eigen::Matrix3d R;
  R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

/// Entries within 1e-15 of 0 or +-1 made exact.
void clean(Eigen::Matrix3d& R) {
  for (int i = 0; i < 9; ++i) {
    double& v = R.data()[i];
    for (double e : {0.0, 1.0, -1.0}) {
      if (std::abs(v - e) < 1e-15) {
        v = e;
      }
    }
  }
}

Eigen::Isometry3d to_isometry(const urdf::Pose& pose,
                              double snap,
                              std::vector<std::string>& notes,
                              const std::string& where) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  const urdf::Rotation& q = pose.rotation;
  Eigen::Matrix3d R = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  if (snap > 0.0) {
    double r, p, y;
    q.getRPY(r, p, y);
    const double rs = snap_angle(r, snap);
    const double ps = snap_angle(p, snap);
    const double ys = snap_angle(y, snap);
    if (rs != r || ps != p || ys != y) {
      char text[256];
      std::snprintf(text, sizeof text,
                    "%s: rpy (%.9g, %.9g, %.9g) snapped to (%.17g, %.17g, %.17g)", where.c_str(), r,
                    p, y, rs, ps, ys);
      notes.emplace_back(text);
      R = rpy_matrix(rs, ps, ys);
    }
  }
  clean(R);
  T.linear() = R;
  return T;
}

/// Mass properties of a URDF link in its own frame (inertia turned from the inertial frame).
Mass link_mass(const urdf::Link& link) {
  Mass m;
  m.links.push_back(link.name);
  if (!link.inertial) {
    return m;
  }
  const urdf::Inertial& in = *link.inertial;
  const urdf::Rotation& q = in.origin.rotation;
  const Eigen::Matrix3d R = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  m.m = in.mass;
  m.c = Eigen::Vector3d(in.origin.position.x, in.origin.position.y, in.origin.position.z);
  m.I = R * I * R.transpose();
  m.has_inertia = true;
  return m;
}

/// `add` (given in a frame at pose T in `into`'s frame) merged into `into`.
void merge(Mass& into, const Mass& add, const Eigen::Isometry3d& T) {
  into.links.insert(into.links.end(), add.links.begin(), add.links.end());
  if (add.m == 0.0 && !add.has_inertia) {
    return;
  }
  const double m = into.m + add.m;
  const Eigen::Vector3d c2 = T * add.c;
  const Eigen::Matrix3d I2 = T.linear() * add.I * T.linear().transpose();
  const Eigen::Vector3d c = m > 0.0 ? Eigen::Vector3d((into.m * into.c + add.m * c2) / m) : into.c;
  const auto shift = [](double mass, const Eigen::Vector3d& d) -> Eigen::Matrix3d {
    return mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  };
  into.I = into.I + shift(into.m, into.c - c) + I2 + shift(add.m, c2 - c);
  into.c = c;
  into.m = m;
  into.has_inertia = into.has_inertia || add.has_inertia;
}

std::string num(double v) {
  if (std::isinf(v)) {
    return v > 0 ? "std::numeric_limits<double>::infinity()"
                 : "-std::numeric_limits<double>::infinity()";
  }
  if (v == 0.0) {
    return "0.0";
  }
  if (v == std::round(v) && std::abs(v) < 1e6) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f", v);
    return text;
  }
  char text[40];
  for (int digits = 15; digits <= 17; ++digits) {  // the shortest text that reads back as v
    std::snprintf(text, sizeof text, "%.*g", digits, v);
    if (std::strtod(text, nullptr) == v) {
      break;
    }
  }
  std::string t = text;
  if (t.find_first_of(".e") == std::string::npos) {
    t += ".0";
  }
  return t;
}

std::string vec(const Eigen::Vector3d& v) {
  return "{" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "}";
}

std::string mat(const Eigen::Matrix3d& R) {
  std::string s = "{";
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      s += num(R(r, c));
      if (r != 2 || c != 2) {
        s += ", ";
      }
    }
  }
  return s + "}";
}

std::string identifier(const std::string& name) {
  std::string out;
  bool upper = true;
  for (char ch : name) {
    if (std::isalnum(static_cast<unsigned char>(ch)) != 0) {
      out += upper ? static_cast<char>(std::toupper(static_cast<unsigned char>(ch))) : ch;
      upper = false;
    } else {
      upper = true;
    }
  }
  if (out.empty() || std::isdigit(static_cast<unsigned char>(out[0])) != 0) {
    out = "Robot" + out;
  }
  return out;
}

/// `text` as the contents of a C++ string literal (quotes and backslashes escaped, control
/// characters dropped).
std::string literal(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
    }
    if (std::iscntrl(static_cast<unsigned char>(ch)) == 0) {
      out += ch;
    }
  }
  return out;
}

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    s += (i ? sep : "") + parts[i];
  }
  return s;
}

std::string type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse_args(argc, argv);
  std::ifstream file(opt.urdf);
  if (!file) {
    fail("cannot read '" + opt.urdf + "'");
  }
  std::stringstream buffer;
  buffer << file.rdbuf();
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(buffer.str());
  if (!model) {
    fail("'" + opt.urdf +
         "' is not a valid URDF (urdfdom could not parse it; see its message "
         "above)");
  }
  for (const std::string& name : {opt.base, opt.tip}) {
    if (!model->getLink(name)) {
      std::vector<urdf::LinkSharedPtr> links;
      model->getLinks(links);
      std::vector<std::string> names;
      for (const auto& l : links) {
        names.push_back(l->name);
      }
      fail("no link '" + name + "' in '" + opt.urdf + "' (its links: " + join(names, ", ") + ")");
    }
  }
  if (opt.base == opt.tip) {
    fail("BASE_LINK and TIP_LINK are the same link '" + opt.base + "'");
  }

  // The joints from the base to the tip, found by walking up from the tip.
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr link = model->getLink(opt.tip); link->name != opt.base;) {
    if (!link->parent_joint) {
      fail("link '" + opt.tip + "' is not below link '" + opt.base + "' in '" + opt.urdf +
           "' (walking up from the tip reached the root '" + link->name + "')");
    }
    path.insert(path.begin(), link->parent_joint);
    link = model->getLink(link->parent_joint->parent_link_name);
  }
  for (std::size_t i = 1; i < path.size(); ++i) {  // links strictly between base and tip
    const urdf::LinkConstSharedPtr link = model->getLink(path[i]->parent_link_name);
    if (link->child_joints.size() > 1) {
      std::vector<std::string> side;
      for (const auto& j : link->child_joints) {
        if (j->name != path[i]->name) {
          side.push_back(j->name);
        }
      }
      fail("the chain from '" + opt.base + "' to '" + opt.tip + "' branches at link '" +
           link->name + "': besides '" + path[i]->name + "', joint(s) " + join(side, ", ") +
           " leave it. Only serial chains are supported: remove the branch from the URDF or "
           "choose a tip before it.");
    }
  }
  for (const auto& j : path) {
    if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::CONTINUOUS &&
        j->type != urdf::Joint::PRISMATIC && j->type != urdf::Joint::FIXED) {
      fail("joint '" + j->name + "' is " + type_name(j->type) +
           ": only revolute, continuous, prismatic and fixed joints are supported");
    }
  }

  std::vector<Row> rows;
  std::vector<std::string> notes;
  std::vector<std::string> dropped;  // links fixed to the base
  std::vector<std::string> flange_joints;
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();  // fixed joints since the last row
  for (const auto& j : path) {
    const Eigen::Isometry3d T = to_isometry(j->parent_to_joint_origin_transform, opt.snap, notes,
                                            "joint '" + j->name + "'");
    const urdf::Link& child = *model->getLink(j->child_link_name);
    if (j->type == urdf::Joint::FIXED) {
      pending = pending * T;
      if (rows.empty()) {
        dropped.push_back(child.name);
      } else {
        merge(rows.back().mass, link_mass(child), pending);
      }
      flange_joints.push_back(j->name);
      continue;
    }
    Row row;
    row.origin = pending * T;
    row.folded = flange_joints;
    flange_joints.clear();
    pending.setIdentity();
    row.joint = j->name;
    row.kind = type_name(j->type);
    row.revolute = j->type != urdf::Joint::PRISMATIC;
    const Eigen::Vector3d a(j->axis.x, j->axis.y, j->axis.z);
    if (!(a.norm() > 0.0)) {
      fail("joint '" + j->name + "' has a zero axis");
    }
    row.axis = a.normalized();
    for (int k = 0; k < 3; ++k) {
      for (double e : {0.0, 1.0, -1.0}) {
        if (std::abs(row.axis[k] - e) < 1e-15) {
          row.axis[k] = e;
        }
      }
    }
    if (j->type == urdf::Joint::CONTINUOUS) {
      row.lower = -std::numeric_limits<double>::infinity();
      row.upper = std::numeric_limits<double>::infinity();
    } else if (j->limits) {
      row.lower = j->limits->lower;
      row.upper = j->limits->upper;
    }
    if (j->limits) {
      row.velocity = j->limits->velocity;
      row.effort = j->limits->effort;
    }
    row.mass = link_mass(child);
    rows.push_back(row);
  }
  if (rows.empty()) {
    fail("no revolute, continuous or prismatic joint between '" + opt.base + "' and '" + opt.tip +
         "'");
  }
  const Eigen::Isometry3d flange = pending;

  const std::string name = opt.name.empty() ? model->getName() : opt.name;
  const std::string ident = opt.ident.empty() ? identifier(name) : opt.ident;
  const std::size_t n = rows.size();
  std::ostringstream h;
  h << "/// \\file\n"
    << "/// \\brief Robot description `" << opt.ns << "::" << ident << "` (\"" << name
    << "\"), generated by urdf_to_header from " << opt.urdf << ", chain from link `" << opt.base
    << "` to link `" << opt.tip << "`.\n"
    << "///\n"
    << "/// Generated file: regenerate it instead of editing it. Rows: one per moving joint, frame "
       "i\n"
    << "/// is the joint's child link frame, base frame 0 is link `" << opt.base << "`.\n";
  if (!dropped.empty()) {
    h << "/// Links fixed to the base (their masses do not enter): " << join(dropped, ", ")
      << ".\n";
  }
  for (const std::string& note : notes) {
    h << "/// Snapped: " << note << ".\n";
  }
  h << "/// Gravity: (" << num(opt.gravity.x()) << ", " << num(opt.gravity.y()) << ", "
    << num(opt.gravity.z())
    << ") m/s^2 in the base frame (a URDF states none; urdf_to_header --gravity).\n"
    << "#pragma once\n\n"
    << "#include <array>\n#include <limits>\n#include <string_view>\n\n"
    << "#include <forcesense/chain/axis_link.hpp>\n#include <forcesense/chain/dh.hpp>\n"
    << "#include <forcesense/chain/dh_rows.hpp>\n\n"
    << "namespace " << opt.ns << " {\n\n"
    << "/// \\brief " << name << " from " << opt.urdf << " (`" << opt.base << "` to `" << opt.tip
    << "`), axis rows.\n"
    << "struct " << ident << " {\n"
    << "  static constexpr std::string_view name = \"" << literal(name)
    << "\";  ///< identifier\n\n"
    << "  /// Joint rows: origin translation [m], rotation (row-major), unit axis, kind.\n"
    << "  static constexpr std::array<forcesense::AxisLink, " << n << "> links{\n";
  for (const Row& r : rows) {
    h << "      // joint " << r.joint << " (" << r.kind << ")";
    if (!r.folded.empty()) {
      h << ", fixed joints folded in front: " << join(r.folded, ", ");
    }
    h << "\n      forcesense::axis_link(" << vec(r.origin.translation()) << ",\n"
      << "                            " << mat(r.origin.linear()) << ",\n"
      << "                            " << vec(r.axis)
      << ", forcesense::JointType::" << (r.revolute ? "revolute" : "prismatic") << "),\n";
  }
  h << "  };\n\n"
    << "  /// Mass [kg], CoG in the link frame [m], inertia about the CoG in link axes (xx, yy, "
       "zz,\n"
    << "  /// xy, xz, yz) [kg m^2], from the URDF inertials.\n"
    << "  static constexpr std::array<forcesense::LinkMass, " << n << "> masses{\n";
  for (const Row& r : rows) {
    const Mass& m = r.mass;
    h << "      // " << join(m.links, " + ") << "\n";
    if (!m.has_inertia) {
      h << "      forcesense::point_mass(0.0, {0.0, 0.0, 0.0}),\n";
      continue;
    }
    h << "      forcesense::rigid_link(" << num(m.m) << ", " << vec(m.c) << ",\n"
      << "                             {" << num(m.I(0, 0)) << ", " << num(m.I(1, 1)) << ", "
      << num(m.I(2, 2)) << ", " << num(m.I(0, 1)) << ", " << num(m.I(0, 2)) << ", "
      << num(m.I(1, 2)) << "}),\n";
  }
  h << "  };\n\n"
    << "  /// Lower, upper [rad or m], velocity [rad/s or m/s], effort [N m or N]; 0 = not given.\n"
    << "  static constexpr std::array<forcesense::JointLimits, " << n << "> limits{\n";
  for (const Row& r : rows) {
    h << "      forcesense::joint_limits(" << num(r.lower) << ", " << num(r.upper) << ", "
      << num(r.velocity) << ", " << num(r.effort) << "),  // " << r.joint << "\n";
  }
  h << "  };\n\n"
    << "  /// Flange: the fixed joints after the last moving joint";
  if (!flange_joints.empty()) {
    h << " (" << join(flange_joints, ", ") << ")";
  } else {
    h << " (none: identity)";
  }
  h << ".\n"
    << "  static constexpr forcesense::FixedTransform flange = forcesense::fixed_transform(\n"
    << "      " << vec(flange.translation()) << ",\n      " << mat(flange.linear()) << ");\n\n"
    << "  /// Gravity in the base frame [m/s^2].\n"
    << "  static constexpr std::array<double, 3> gravity{" << num(opt.gravity.x()) << ", "
    << num(opt.gravity.y()) << ", " << num(opt.gravity.z()) << "};\n"
    << "};\n\n"
    << "}  // namespace " << opt.ns << "\n";

  std::ofstream out(opt.output);
  out << h.str();
  out.close();
  if (!out) {
    fail("cannot write '" + opt.output + "'", exit_write);
  }
  return 0;
}
