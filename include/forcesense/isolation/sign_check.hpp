/// \file
/// \brief `check_sign_convention`: from static samples of a six-axis sensor in a few poses with a
/// known tool, detects a flipped axis, a left-handed sensor frame, a wrong mounting rotation or a
/// wrong scale (each a known bug of public drivers and URDFs) and says which. Setup code.
///
/// Method. With a known tool, the model predicts the force each pose should read,
/// `f_model_k = internal(state_k, payload)` (force part, sensor frame). Fitting
/// `f_measured_k = A f_model_k + b` over K >= 5 poses whose gravity directions span the sensor
/// frame gives the map A the real sensor applies, whatever the unknown bias b. Its nearest
/// orthogonal matrix Q (polar decomposition, `A = s Q P`) and scale s are then read:
///   - det Q < 0, Q diagonal: the axes with -1 are flipped (all three: the force's sign is
///     reversed, the reading is the force the sensor exerts);
///   - det Q < 0 otherwise: a left-handed frame (for example two axes swapped), named as the
///     signed permutation nearest Q when there is one;
///   - det Q > 0 and Q not the identity: the mounting rotation differs from the model by Q's
///     angle and axis (180 degrees about an axis is also "two axes flipped");
///   - s away from 1: the units or the gain differ (lbf read as N gives 0.2248).
/// The torques are then compared per axis with the model's torques, both as modelled and turned
/// by Q, and the reference that fits better is reported with the sign of each axis it excites.
/// Tolerances are widened to four standard errors of the fit when the data are noisier; noise is
/// estimated from the fit's residuals.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <span>
#include <string>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Tolerances of `check_sign_convention`.
struct SignCheckOptions {
  double angle_tolerance = units::from_deg(3.0);  ///< a rotation below this is none [rad], > 0
  double scale_tolerance = 0.03;  ///< a relative scale or gain error below this is none, > 0
};

/// \brief What `check_sign_convention` found.
struct SignCheck {
  bool consistent = false;  ///< no defect found: the sensor matches the model (torque axes the
                            ///< poses do not excite are not checked; see torque_axis_excited)
  std::string finding;      ///< the defects in words, with what to change
  Matrix3 A = Matrix3::Identity();           ///< fitted map, f_measured = A f_model + b
  Matrix3 Q = Matrix3::Identity();           ///< nearest orthogonal matrix to A (det +-1)
  double force_scale = 1.0;                  ///< mean singular value of A
  bool left_handed = false;                  ///< det Q < 0
  std::array<bool, 3> force_axis_flipped{};  ///< Q is diagonal with -1 on these axes
  bool rotated = false;                      ///< det Q > 0 and Q's angle above the tolerance
  double rotation_angle = 0.0;               ///< angle of Q when det Q > 0 [rad]
  Vector3 rotation_axis = Vector3::UnitZ();  ///< axis of Q, sensor frame (when rotated)
  /// Per torque axis: +1 agrees, -1 flipped, 0 neither (or not excited by these poses),
  /// relative to the reference below.
  std::array<int, 3> torque_axis_sign{};
  /// Per torque axis: the poses make a moment about it that stands out of the noise.
  std::array<bool, 3> torque_axis_excited{};
  bool torque_follows_force_frame = false;  ///< torques fit Q n_model better than n_model
  Vector6 bias = Vector6::Zero();           ///< fitted offsets [N, N·m]
  double force_residual_rms = 0.0;          ///< [N]
  double torque_residual_rms = 0.0;         ///< [N·m]
};

namespace detail {

inline const char* axis_name(Eigen::Index i) {
  return i == 0 ? "x" : (i == 1 ? "y" : "z");
}

}  // namespace detail

/// \brief Checks the sign convention, handedness, mounting rotation and scale of a six-axis
/// sensor against its model from static samples with a known tool.
///
/// Refuses: `invalid_argument` (different counts, bad options), `too_few_samples` (K < 5: four
/// parameters per axis plus a residual to estimate the noise), `not_finite` (a sample fails the
/// sensor's check or a state is invalid; the index is named), `degenerate` (the predicted
/// forces do not span three directions: the poses must turn the sensor relative to gravity),
/// `ill_conditioned` (too noisy to resolve the tolerances: average longer or carry a heavier
/// tool).
/// \param[in] sensor  the sensor as modelled (mounting, tool)
/// \param[in] states  chain state of each static pose (dim K)
/// \param[in] samples the sensor's reading in each pose, averaged over a still window
/// \param[in] payload the known payload held during the samples (CoG in the tool frame)
/// \param[in] options tolerances
/// \return the finding
/// \note Setup code: allocates.
template <class S, class State>

  requires SixAxisSensor<S, State> Expected<SignCheck> check_sign_convention(
      const S& sensor,
      std::span<const State> states,
      std::span<const typename S::Sample> samples,
      const Payload& payload = {},
      const SignCheckOptions& options = {}) {
    if (states.size() != samples.size()) {
      return make_error(Errc::invalid_argument, "check_sign_convention: give one state per sample");
    }
    if (!(options.angle_tolerance > 0.0) || !(options.scale_tolerance > 0.0)) {
      return make_error(Errc::invalid_argument, "check_sign_convention: tolerances must be > 0");
    }
    const auto K = static_cast<Eigen::Index>(samples.size());
    if (K < 5) {
      return make_error(Errc::too_few_samples,
                        "check_sign_convention: " + std::to_string(K) +
                            " static samples; take at least 5 poses that turn the sensor "
                            "relative to gravity");
    }
    Eigen::MatrixXd X(K, 4);
    Eigen::MatrixXd Yf(K, 3);
    Eigen::MatrixXd Yn(K, 3);
    Eigen::MatrixXd Nm(K, 3);
    for (Eigen::Index k = 0; k < K; ++k) {
      const auto& smp = samples[static_cast<std::size_t>(k)];
      const auto& st = states[static_cast<std::size_t>(k)];
      if (!sensor.check(smp).ok()) {
        return make_error(Errc::not_finite, "check_sign_convention: sample " + std::to_string(k) +
                                                " fails the sensor check; retake it");
      }
      if (!st.valid()) {
        return make_error(Errc::not_finite,
                          "check_sign_convention: state " + std::to_string(k) + " is invalid");
      }
      const Vector6 model = sensor.internal(st, payload);
      X.block(k, 0, 1, 3) = model.head<3>().transpose();
      X(k, 3) = 1.0;
      Nm.row(k) = model.tail<3>().transpose();
      Yf.row(k) = smp.value.template head<3>().transpose();
      Yn.row(k) = smp.value.template tail<3>().transpose();
    }
    if (!X.allFinite() || !Nm.allFinite()) {
      return make_error(Errc::not_finite, "check_sign_convention: the model is not finite");
    }
    // The predicted forces must span three directions about their mean.
    const Eigen::MatrixXd Fc = X.leftCols(3).rowwise() - X.leftCols(3).colwise().mean();
    const Eigen::JacobiSVD<Eigen::MatrixXd> span_svd(Fc);
    const Eigen::Vector3d span = span_svd.singularValues();
    if (!(span(2) > 0.05 * span(0))) {
      return make_error(Errc::degenerate,
                        "check_sign_convention: the predicted forces do not span three directions "
                        "(weakest/strongest " +
                            detail::format_number<3>(span(2) / span(0)) +
                            "); choose poses that point gravity along different sensor axes, and "
                            "a tool heavy enough to read");
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> xs(X, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::MatrixXd B = xs.solve(Yf);  // 4 x 3
    SignCheck out;
    out.A = B.topRows(3).transpose();
    out.bias.head<3>() = B.row(3).transpose();
    const Eigen::MatrixXd Rf = Yf - X * B;
    const double dof = static_cast<double>(K - 4);
    const double sigma_f = std::sqrt(Rf.squaredNorm() / (3.0 * dof));
    out.force_residual_rms = std::sqrt(Rf.squaredNorm() / static_cast<double>(3 * K));
    // Standard error of A's entries, relative to the force scale: the angle the fit can resolve.
    Eigen::Vector4d inv_sv2;
    for (int i = 0; i < 4; ++i) {
      inv_sv2(i) = 1.0 / (xs.singularValues()(i) * xs.singularValues()(i));
    }
    const Eigen::Matrix4d XtXi = xs.matrixV() * inv_sv2.asDiagonal() * xs.matrixV().transpose();
    const double se_A = sigma_f * std::sqrt(XtXi.topLeftCorner<3, 3>().diagonal().maxCoeff());

    const Eigen::JacobiSVD<Matrix3> as(out.A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    out.Q = as.matrixU() * as.matrixV().transpose();
    const Vector3 sv = as.singularValues();
    out.force_scale = sv.mean();
    const double rel_se = se_A / std::max(out.force_scale, 1e-300);
    const double angle_tol = std::max(options.angle_tolerance, 4.0 * rel_se);
    const double scale_tol = std::max(options.scale_tolerance, 4.0 * rel_se);
    if (4.0 * rel_se > 3.0 * options.angle_tolerance) {
      return make_error(Errc::ill_conditioned,
                        "check_sign_convention: too noisy to resolve " +
                            detail::format_number<3>(units::to_deg(options.angle_tolerance)) +
                            " deg (the fit resolves " +
                            detail::format_number<3>(units::to_deg(4.0 * rel_se)) +
                            " deg); average longer, use more poses or carry a heavier tool");
    }
    std::string finding;
    const auto add = [&finding](const std::string& s) {
      if (!finding.empty()) {
        finding += "; ";
      }
      finding += s;
    };
    const double cos_tol = std::cos(angle_tol);
    const bool diagonal = std::abs(out.Q(0, 0)) >= cos_tol && std::abs(out.Q(1, 1)) >= cos_tol &&
                          std::abs(out.Q(2, 2)) >= cos_tol;
    if (out.Q.determinant() < 0.0) {
      out.left_handed = true;
      if (diagonal) {
        int flipped = 0;
        std::string axes;
        for (Eigen::Index i = 0; i < 3; ++i) {
          if (out.Q(i, i) < 0.0) {
            out.force_axis_flipped[static_cast<std::size_t>(i)] = true;
            ++flipped;
            axes += axes.empty() ? "" : ", ";
            axes += detail::axis_name(i);
          }
        }
        if (flipped == 3) {
          add("all three force axes are flipped: the reading is the force the sensor exerts, not "
              "the one it receives; negate the force (and check the torque below)");
        } else {
          add("force axis " + axes +
              " is flipped (its sign is reversed); negate that component in the driver or the "
              "calibration matrix");
        }
      } else {
        // Nearest signed permutation, when Q is one.
        std::array<Eigen::Index, 3> col{};
        bool permutation = true;
        for (Eigen::Index i = 0; i < 3; ++i) {
          Eigen::Index j = 0;
          const double v = out.Q.row(i).cwiseAbs().maxCoeff(&j);
          col[static_cast<std::size_t>(i)] = j;
          permutation = permutation && v >= cos_tol;
        }
        permutation = permutation && col[0] != col[1] && col[1] != col[2] && col[0] != col[2];
        std::string map;
        if (permutation) {
          for (Eigen::Index i = 0; i < 3; ++i) {
            const Eigen::Index j = col[static_cast<std::size_t>(i)];
            map += std::string(i == 0 ? "" : ", ") + "measured " + detail::axis_name(i) +
                   " = model " + (out.Q(i, j) < 0.0 ? "-" : "+") + detail::axis_name(j);
          }
          add("the sensor frame is left-handed (" + map +
              "): the driver swaps or mirrors axes; fix the axis order in the driver");
        } else {
          add("the sensor frame is left-handed (a reflection combined with a rotation): the "
              "measured map has determinant -1; check the driver's axis order and signs");
        }
      }
    } else {
      const Eigen::AngleAxisd aa(out.Q);
      out.rotation_angle = aa.angle();
      out.rotation_axis = aa.axis();
      if (out.rotation_angle > angle_tol) {
        out.rotated = true;
        std::string s = "the mounting rotation differs from the model by " +
                        detail::format_number<3>(units::to_deg(out.rotation_angle)) +
                        " deg about (" + detail::format_number<3>(aa.axis().x()) + ", " +
                        detail::format_number<3>(aa.axis().y()) + ", " +
                        detail::format_number<3>(aa.axis().z()) +
                        ") of the sensor frame; use T_body_sensor * Q^T";
        if (diagonal) {
          for (Eigen::Index i = 0; i < 3; ++i) {
            if (out.Q(i, i) > 0.0) {
              s += " (equivalently: the two axes other than " + std::string(detail::axis_name(i)) +
                   " are flipped)";
            }
          }
        }
        add(s);
      }
    }
    if (std::abs(out.force_scale - 1.0) > scale_tol) {
      add("the force scale is " + detail::format_number<3>(out.force_scale) +
          " times the model (lbf read as N gives 0.2248, N read as lbf 4.448; otherwise a "
          "calibration gain)");
    }
    if (sv.maxCoeff() / sv.minCoeff() - 1.0 > scale_tol) {
      add("the force axes have different gains (" + detail::format_number<3>(sv(0)) + ", " +
          detail::format_number<3>(sv(1)) + ", " + detail::format_number<3>(sv(2)) +
          "): the calibration matrix does not match this sensor");
    }

    // Torques, per axis, against the model and against the model turned by Q.
    const Eigen::MatrixXd NmQ = Nm * out.Q.transpose();

    struct AxisFit {
      std::array<int, 3> sign{};
      std::array<bool, 3> excited{};
      Vector3 offset = Vector3::Zero();
      double rss = 0.0;
    };

    const auto fit_axes = [&](const Eigen::MatrixXd& ref) {
      AxisFit f;
      for (Eigen::Index i = 0; i < 3; ++i) {
        const Eigen::VectorXd x = ref.col(i);
        const Eigen::VectorXd y = Yn.col(i);
        const double xm = x.mean();
        const double ym = y.mean();
        const double sxx = (x.array() - xm).square().sum();
        const double sxy = ((x.array() - xm) * (y.array() - ym)).sum();
        const double a = sxx > 0.0 ? sxy / sxx : 0.0;
        f.offset(i) = ym - a * xm;
        const double rss = ((y.array() - ym) - a * (x.array() - xm)).square().sum();
        f.rss += rss;
        const double sigma = std::sqrt(rss / static_cast<double>(K - 2));
        const double spread = std::sqrt(sxx / static_cast<double>(K));
        const bool excited =
            spread > 10.0 * sigma && spread > 1e-9 * (x.cwiseAbs().maxCoeff() + 1e-12);
        const double a_se = sxx > 0.0 ? sigma / std::sqrt(sxx) : 0.0;
        const double tol = std::max(scale_tol, 4.0 * a_se);
        int sign = 0;
        if (excited && std::abs(a - 1.0) <= tol) {
          sign = 1;
        } else if (excited && std::abs(a + 1.0) <= tol) {
          sign = -1;
        }
        f.sign[static_cast<std::size_t>(i)] = sign;
        f.excited[static_cast<std::size_t>(i)] = excited;
      }
      return f;
    };
    const AxisFit plain = fit_axes(Nm);
    const AxisFit turned = fit_axes(NmQ);
    // With a diagonal Q the per-axis gains of both references fit equally well (a gain's sign
    // absorbs the axis' sign): a proper rotation turns the torques too, a flipped force axis is a
    // driver's sign error that leaves them as modelled.
    const bool use_turned = diagonal ? out.Q.determinant() > 0.0 : turned.rss < plain.rss;
    const AxisFit& tf = use_turned ? turned : plain;
    out.torque_follows_force_frame = use_turned;
    out.torque_axis_sign = tf.sign;
    out.torque_axis_excited = tf.excited;
    out.bias.tail<3>() = tf.offset;
    out.torque_residual_rms = std::sqrt(tf.rss / static_cast<double>(3 * K));
    const bool q_is_identity = (out.Q - Matrix3::Identity()).norm() < 1e-12;
    std::string unchecked;
    for (Eigen::Index i = 0; i < 3; ++i) {
      const int s = tf.sign[static_cast<std::size_t>(i)];
      if (!tf.excited[static_cast<std::size_t>(i)]) {
        unchecked += std::string(unchecked.empty() ? "" : ", ") + detail::axis_name(i);
        continue;
      }
      const std::string ref = use_turned && !q_is_identity ? " (in the force's frame)" : "";
      if (s == -1) {
        add("torque axis " + std::string(detail::axis_name(i)) + " is flipped" + ref +
            "; negate that component");
      } else if (s == 0) {
        add("torque axis " + std::string(detail::axis_name(i)) + " does not follow the model" +
            ref + ": check the torque part of the calibration matrix");
      }
    }
    out.consistent = finding.empty();
    if (finding.empty()) {
      finding =
          "consistent: the sensor matches the model (axes, handedness, mounting rotation and "
          "scale)";
    }
    if (!unchecked.empty()) {
      finding += "; torque axis " + unchecked +
                 " not checked: these poses make no moment about it above the noise";
    }
    out.finding = finding;
    return out;
  }

}  // namespace forcesense
