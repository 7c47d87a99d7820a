// Filters of signal/filters.hpp: exact outputs on hand-computed sequences for every sample type,
// NaN/Inf handling, the low-pass step response against its closed form, the median spike guard,
// and the stale-sample guard (gaps, reordering, uint32 wraparound, time gaps).
//
// Every filter is linear (averages, low-pass) or order-equivariant per component (median), so a
// sample of type T is built as `v * c_T` with a fixed per-type coefficient vector c_T whose
// components alternate in sign (1, -2, 3, -4, ...): the expected output for a scalar sequence
// v_1, v_2, ... computed by hand is then `mean(v) * c_T` (or `median(v) * c_T`, since negating a
// component reverses its order and keeps its median).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>

#include <Eigen/Core>

#include <forcesense/core/spatial.hpp>
#include <forcesense/signal/filters.hpp>

#include "support/catch.hpp"

using Catch::Matchers::WithinAbs;
using forcesense::BlockAverage;
using forcesense::Filtered;
using forcesense::Health;
using forcesense::LowPass;
using forcesense::RunningAverage;
using forcesense::SpikeGuard;
using forcesense::StaleGuard;
using forcesense::StaleReason;
using forcesense::Wrench;

namespace {
using Vector3 = forcesense::Vector3;
using Vector6 = forcesense::Vector6;
using Vector7 = Eigen::Matrix<double, 7, 1>;   // joint torques of a 7-DOF arm
using Matrix23 = Eigen::Matrix<double, 2, 3>;  // a fixed-size matrix is a sample too

constexpr double k_nan = std::numeric_limits<double>::quiet_NaN();
constexpr double k_inf = std::numeric_limits<double>::infinity();
// A named constant: Catch 2.13 GENERATE reads a temporary such as -k_inf as 0.
constexpr double k_minus_inf = -k_inf;

// The components of a sample, in a fixed order (Wrench: force then torque).
Eigen::VectorXd comps(double x) {
  return Eigen::VectorXd::Constant(1, x);
}

template <int R, int C>
Eigen::VectorXd comps(const Eigen::Matrix<double, R, C>& x) {
  return Eigen::Map<const Eigen::VectorXd>(x.data(), R * C);
}

Eigen::VectorXd comps(const Wrench& w) {
  return w.to_vector_fn();
}

template <class T>
T from_comps(const Eigen::VectorXd& c);

template <>
double from_comps<double>(const Eigen::VectorXd& c) {
  return c(0);
}

template <>
Vector3 from_comps<Vector3>(const Eigen::VectorXd& c) {
  return c;
}

template <>
Vector6 from_comps<Vector6>(const Eigen::VectorXd& c) {
  return c;
}

template <>
Vector7 from_comps<Vector7>(const Eigen::VectorXd& c) {
  return c;
}

template <>
Matrix23 from_comps<Matrix23>(const Eigen::VectorXd& c) {
  return Eigen::Map<const Matrix23>(c.data());
}

template <>
Wrench from_comps<Wrench>(const Eigen::VectorXd& c) {
  return Wrench::from_vector_fn(c);
}

// The number of components of a sample type (from the type: a default-constructed Eigen sample
// is uninitialised, and reading it is what GCC's -Os and -O3 rightly warn about).
template <class T>
Eigen::Index dim() {
  if constexpr (std::is_same_v<T, double>) {
    return 1;
  } else if constexpr (std::is_same_v<T, Wrench>) {
    return 6;
  } else {
    return T::SizeAtCompileTime;
  }
}

// c_T: 1, -2, 3, -4, ...
template <class T>
Eigen::VectorXd coefficients() {
  Eigen::VectorXd c(dim<T>());
  for (Eigen::Index k = 0; k < c.size(); ++k) {
    c(k) = (k % 2 == 0 ? 1.0 : -1.0) * static_cast<double>(k + 1);
  }
  return c;
}

template <class T>
T sample(double v) {
  return from_comps<T>(v * coefficients<T>());
}

// `sample(v)` with one component replaced by a bad value (NaN or Inf).
template <class T>
T with_bad(double v, double bad, Eigen::Index component) {
  Eigen::VectorXd c = v * coefficients<T>();
  c(component % c.size()) = bad;
  return from_comps<T>(c);
}

// A plain loop, not `(a - v * c).cwiseAbs().maxCoeff()`: for T = double the vectors have one
// element, and GCC 12 at -O3 (CMake's Release flags) inlines Eigen's vectorised reduction, keeps
// its two-element SSE load on a branch that the run-time size check makes dead, and reports
// `-Wmaybe-uninitialized` in emmintrin.h for it (a false positive of GCC's middle end on dead
// vectorised code, of the kind reported in Eigen issue 2506 / GCC bug 106247).
template <class T>
void check_value(const T& actual, double v, double tol) {
  const Eigen::VectorXd a = comps(actual);
  const Eigen::VectorXd c = coefficients<T>();
  REQUIRE(a.allFinite());
  double worst = 0.0;
  for (Eigen::Index k = 0; k < a.size(); ++k) {
    worst = std::max(worst, std::abs(a(k) - v * c(k)));
  }
  CHECK_THAT(worst, WithinAbs(0.0, tol));
}

// The per-cycle failure rule: an output that is not ok is all NaN, whatever `v` says it held.
template <class T>
void check_nan(const T& actual) {
  CHECK(comps(actual).array().isNaN().all());
}

template <class T>
void check_output(const Filtered<T>& out, Health status, double v, double tol = 1e-12) {
  CHECK(out.status == status);
  if (status == Health::ok) {
    check_value(out.value, v, tol);
  } else {
    check_nan(out.value);
  }
}

template <class T>
void check_block(const std::optional<Filtered<T>>& out,
                 Health status,
                 double v,
                 double tol = 1e-12) {
  REQUIRE(out.has_value());
  check_output(*out, status, v, tol);
}

LowPass<double> must(forcesense::Expected<LowPass<double>> e) {
  REQUIRE(e.has_value());
  return *e;
}

template <class T>
LowPass<T> make_alpha(double alpha) {
  auto lp = LowPass<T>::from_alpha(alpha);
  REQUIRE(lp.has_value());
  return *lp;
}

StaleGuard make_guard(std::uint32_t max_lost, double max_time_gap) {
  auto g = StaleGuard::make({max_lost, max_time_gap});
  REQUIRE(g.has_value());
  return *g;
}
}  // namespace

TEST_CASE("filter sample types are double and fixed-size double Eigen matrices and Wrench",
          "[signal][filters][concepts]") {
  using forcesense::FilterSample;
  STATIC_REQUIRE(FilterSample<double>);
  STATIC_REQUIRE(FilterSample<Vector3>);
  STATIC_REQUIRE(FilterSample<Vector6>);
  STATIC_REQUIRE(FilterSample<Vector7>);
  STATIC_REQUIRE(FilterSample<Matrix23>);
  STATIC_REQUIRE(FilterSample<Eigen::Matrix<double, 1, 4>>);
  STATIC_REQUIRE(FilterSample<Wrench>);
  // Dynamic sizes would allocate; other scalars and unrelated types have no traits.
  STATIC_REQUIRE_FALSE(FilterSample<Eigen::VectorXd>);
  STATIC_REQUIRE_FALSE(FilterSample<Eigen::MatrixXd>);
  STATIC_REQUIRE_FALSE(FilterSample<Eigen::Matrix<double, 3, Eigen::Dynamic>>);
  STATIC_REQUIRE_FALSE(FilterSample<Eigen::Vector3f>);
  STATIC_REQUIRE_FALSE(FilterSample<float>);
  STATIC_REQUIRE_FALSE(FilterSample<int>);
  STATIC_REQUIRE_FALSE(FilterSample<forcesense::Twist>);
}

// ---------------------------------------------------------------------------------------------
// BlockAverage

TEMPLATE_TEST_CASE("BlockAverage gives one mean per block of N samples",
                   "[signal][filters][block_average]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  BlockAverage<T, 4> avg;
  CHECK(avg.output().status == Health::warming_up);
  // Block 1: 1, 2, 3, 6 -> 12 / 4 = 3.
  CHECK_FALSE(avg.push(sample<T>(1.0)).has_value());
  CHECK_FALSE(avg.push(sample<T>(2.0)).has_value());
  CHECK_FALSE(avg.push(sample<T>(3.0)).has_value());
  CHECK(avg.filled() == 3);
  CHECK(avg.output().status == Health::warming_up);
  check_block(avg.push(sample<T>(6.0)), Health::ok, 3.0, 0.0);
  CHECK(avg.filled() == 0);
  // Block 2: 0.5, 0.25, -1, 2.25 -> 2 / 4 = 0.5; the output holds block 1 meanwhile.
  CHECK_FALSE(avg.push(sample<T>(0.5)).has_value());
  CHECK_FALSE(avg.push(sample<T>(0.25)).has_value());
  CHECK_FALSE(avg.push(sample<T>(-1.0)).has_value());
  check_output(avg.output(), Health::ok, 3.0, 0.0);
  check_block(avg.push(sample<T>(2.25)), Health::ok, 0.5, 0.0);
  check_output(avg.output(), Health::ok, 0.5, 0.0);
}

TEMPLATE_TEST_CASE("BlockAverage of 10 samples is the 10-sample data point of the thesis",
                   "[signal][filters][block_average]",
                   double,
                   Vector6,
                   Wrench) {
  using T = TestType;
  BlockAverage<T, 10> avg;
  STATIC_REQUIRE(BlockAverage<T, 10>::block_size == 10);
  std::optional<Filtered<T>> out;
  for (int i = 1; i <= 10; ++i) {
    out = avg.push(sample<T>(static_cast<double>(i)));
    CHECK(out.has_value() == (i == 10));
  }
  check_block(out, Health::ok, 5.5);  // (1 + ... + 10) / 10
  for (int i = 11; i <= 20; ++i) {
    out = avg.push(sample<T>(static_cast<double>(i)));
  }
  check_block(out, Health::ok, 15.5);  // (11 + ... + 20) / 10
}

TEST_CASE("BlockAverage sums a block exactly even across large cancellations",
          "[signal][filters][block_average]") {
  // 1e16 + 1 - 1e16 + 1 = 2 exactly, mean 0.5; a plain double sum gives 1 (mean 0.25), since
  // 1e16 + 1 rounds to 1e16.
  BlockAverage<double, 4> avg;
  avg.push(1e16);
  avg.push(1.0);
  avg.push(-1e16);
  const auto out = avg.push(1.0);
  REQUIRE(out.has_value());
  CHECK(out->status == Health::ok);
  CHECK(out->value == 0.5);
}

TEMPLATE_TEST_CASE("BlockAverage flags the block that held a NaN or Inf and recovers on the next",
                   "[signal][filters][block_average][nan]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  const double bad = GENERATE(k_nan, k_inf, k_minus_inf);
  const auto component = static_cast<Eigen::Index>(GENERATE(0, 1, 5));
  const bool bad_first = GENERATE(true, false);
  BlockAverage<T, 2> avg;
  avg.push(sample<T>(1.0));
  check_block(avg.push(sample<T>(3.0)), Health::ok, 2.0);
  // The block holding the bad sample is a fault (its value NaN), and the bad sample did not
  // enter the sum (the next block is exact).
  if (bad_first) {
    avg.push(with_bad<T>(7.0, bad, component));
    check_block(avg.push(sample<T>(5.0)), Health::fault, 2.0);
  } else {
    avg.push(sample<T>(5.0));
    check_block(avg.push(with_bad<T>(7.0, bad, component)), Health::fault, 2.0);
  }
  check_output(avg.output(), Health::fault, 2.0);
  avg.push(sample<T>(4.0));
  check_block(avg.push(sample<T>(6.0)), Health::ok, 5.0);
}

TEST_CASE("BlockAverage counts push_fault as a bad sample of its block",
          "[signal][filters][block_average][nan]") {
  BlockAverage<Wrench, 3> avg;
  avg.push(sample<Wrench>(1.0));
  avg.push_fault();
  const auto faulted = avg.push(sample<Wrench>(2.0));
  REQUIRE(faulted.has_value());
  CHECK(faulted->status == Health::fault);
  check_nan(faulted->value);  // a fault: NaN
  avg.push(sample<Wrench>(1.0));
  avg.push(sample<Wrench>(2.0));
  check_block(avg.push(sample<Wrench>(6.0)), Health::ok, 3.0);
  avg.reset();
  CHECK(avg.output().status == Health::warming_up);
  CHECK(avg.filled() == 0);
  check_nan(avg.output().value);
}

TEST_CASE("BlockAverage flags a block whose mean overflows", "[signal][filters][block_average]") {
  const double big = std::numeric_limits<double>::max();
  BlockAverage<double, 2> avg;
  avg.push(big);
  const auto out = avg.push(big);
  REQUIRE(out.has_value());
  CHECK(out->status == Health::fault);
  CHECK(std::isnan(out->value));  // a fault is NaN, never the overflowed +Inf
}

// ---------------------------------------------------------------------------------------------
// RunningAverage

TEMPLATE_TEST_CASE("RunningAverage gives the mean of the last N samples on every sample",
                   "[signal][filters][running_average]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  RunningAverage<T, 3> avg;
  check_output(avg.push(sample<T>(3.0)), Health::warming_up, 0.0, 0.0);
  check_output(avg.push(sample<T>(6.0)), Health::warming_up, 0.0, 0.0);
  check_output(avg.push(sample<T>(9.0)), Health::ok, 6.0);    // (3 + 6 + 9) / 3
  check_output(avg.push(sample<T>(12.0)), Health::ok, 9.0);   // (6 + 9 + 12) / 3
  check_output(avg.push(sample<T>(0.0)), Health::ok, 7.0);    // (9 + 12 + 0) / 3
  check_output(avg.push(sample<T>(-3.0)), Health::ok, 3.0);   // (12 + 0 - 3) / 3
  check_output(avg.push(sample<T>(-3.0)), Health::ok, -2.0);  // (0 - 3 - 3) / 3
  check_output(avg.output(), Health::ok, -2.0);
  avg.reset();
  check_output(avg.output(), Health::warming_up, 0.0, 0.0);
  check_output(avg.push(sample<T>(1.0)), Health::warming_up, 0.0, 0.0);
}

TEST_CASE("RunningAverage of one sample passes samples through",
          "[signal][filters][running_average]") {
  RunningAverage<double, 1> avg;
  CHECK(avg.push(2.5).value == 2.5);
  CHECK(avg.push(-7.0).value == -7.0);
  CHECK(avg.output().ok());
}

TEST_CASE("RunningAverage forgets a huge sample exactly once it leaves the window",
          "[signal][filters][running_average]") {
  // Window 2: [1e16, 1], [1, 1], [1, 1]. A plain running sum would hold 1e16 + 1 -> 1e16, then
  // + 1 - 1e16 -> 0 and report a mean of 0 for the window [1, 1].
  RunningAverage<double, 2> avg;
  avg.push(1e16);
  avg.push(1.0);
  const Filtered<double> out = avg.push(1.0);
  CHECK(out.status == Health::ok);
  CHECK(out.value == 1.0);
  CHECK(avg.push(1.0).value == 1.0);
}

TEMPLATE_TEST_CASE("RunningAverage flags a fault until N valid samples follow a NaN or Inf",
                   "[signal][filters][running_average][nan]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  const double bad = GENERATE(k_nan, k_inf, k_minus_inf);
  const auto component = static_cast<Eigen::Index>(GENERATE(0, 1, 5));
  RunningAverage<T, 3> avg;
  avg.push(sample<T>(1.0));
  avg.push(sample<T>(2.0));
  check_output(avg.push(sample<T>(3.0)), Health::ok, 2.0);
  check_output(avg.push(with_bad<T>(100.0, bad, component)), Health::fault, 2.0);
  check_output(avg.push(sample<T>(4.0)), Health::fault, 2.0);
  check_output(avg.push(sample<T>(5.0)), Health::fault, 2.0);
  // The window holds 4, 5, 6 only: the bad sample never entered the sum.
  check_output(avg.push(sample<T>(6.0)), Health::ok, 5.0);
  check_output(avg.push(sample<T>(7.0)), Health::ok, 6.0);
}

TEST_CASE("RunningAverage reports a fault during warm-up as fault and not as warming_up",
          "[signal][filters][running_average][nan]") {
  RunningAverage<Vector6, 2> avg;
  CHECK(avg.push(sample<Vector6>(1.0)).status == Health::warming_up);
  CHECK(avg.push_fault().status == Health::fault);
  CHECK(avg.push(sample<Vector6>(2.0)).status == Health::fault);
  check_output(avg.push(sample<Vector6>(4.0)), Health::ok, 3.0);
}

// ---------------------------------------------------------------------------------------------
// LowPass

TEMPLATE_TEST_CASE("LowPass with alpha 0.5 follows the hand-computed recursion",
                   "[signal][filters][low_pass]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  LowPass<T> lp = make_alpha<T>(0.5);
  CHECK(lp.alpha() == 0.5);
  CHECK(lp.settle_samples() == 2);  // ceil(1 / ln 2) = ceil(1.44)
  // y = x_1 = 4 (initialised, not yet settled), then y += (x - y) / 2.
  check_output(lp.push(sample<T>(4.0)), Health::warming_up, 0.0, 0.0);
  check_output(lp.push(sample<T>(0.0)), Health::ok, 2.0, 0.0);
  check_output(lp.push(sample<T>(2.0)), Health::ok, 2.0, 0.0);
  check_output(lp.push(sample<T>(6.0)), Health::ok, 4.0, 0.0);
  check_output(lp.push(sample<T>(-4.0)), Health::ok, 0.0, 0.0);
  lp.reset();
  check_output(lp.output(), Health::warming_up, 0.0, 0.0);
  check_output(lp.push(sample<T>(8.0)), Health::warming_up, 0.0, 0.0);
  check_output(lp.push(sample<T>(8.0)), Health::ok, 8.0, 0.0);
}

TEMPLATE_TEST_CASE("LowPass step response from rest is 1 - exp(-k dt / tau)",
                   "[signal][filters][low_pass]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Wrench) {
  using T = TestType;
  const double tau = 0.05;
  const double dt = 0.01;
  auto made = LowPass<T>::from_time_constant(tau, dt);
  REQUIRE(made.has_value());
  LowPass<T> lp = *made;
  CHECK(lp.settle_samples() == 5);
  // alpha = 1 - exp(-dt/tau), so y_k = 1 - (1 - alpha)^k = 1 - exp(-k dt / tau).
  CHECK_THAT(lp.alpha(), WithinAbs(1.0 - std::exp(-dt / tau), 1e-16));
  check_output(lp.reset_to(sample<T>(0.0)), Health::ok, 0.0, 0.0);
  for (int k = 1; k <= 60; ++k) {
    const double t = k * dt;
    // Tolerance: each step rounds once (~1e-16 relative); 60 steps stay far below 1e-13.
    check_output(lp.push(sample<T>(1.0)), Health::ok, 1.0 - std::exp(-t / tau), 1e-13);
  }
  // One time constant after the step, the output is 1 - 1/e of it.
  lp.reset_to(sample<T>(0.0));
  Filtered<T> out;
  for (int k = 1; k <= 5; ++k) {
    out = lp.push(sample<T>(2.0));
  }
  check_output(out, Health::ok, 2.0 * (1.0 - std::exp(-1.0)), 1e-13);
}

TEST_CASE("LowPass from a cutoff uses tau = 1 / (2 pi f_c)", "[signal][filters][low_pass]") {
  const double f_c = 5.0;
  const double dt = 0.001;
  const LowPass<double> lp = must(LowPass<double>::from_cutoff(f_c, dt));
  const double two_pi = 2.0 * 3.14159265358979323846;
  CHECK_THAT(lp.alpha(), WithinAbs(1.0 - std::exp(-two_pi * f_c * dt), 1e-15));
  CHECK(lp.settle_samples() == 32);  // ceil(1 / (2 pi * 5 Hz * 1 ms)) = ceil(31.8)
}

TEST_CASE("LowPass with alpha 1 passes samples through", "[signal][filters][low_pass]") {
  LowPass<double> lp = make_alpha<double>(1.0);
  CHECK(lp.settle_samples() == 1);
  CHECK(lp.push(3.0).value == 3.0);
  CHECK(lp.push(-1.5).value == -1.5);
  CHECK(lp.output().ok());
}

TEST_CASE("LowPass refuses non-positive or non-finite or unusable parameters",
          "[signal][filters][low_pass]") {
  using forcesense::Errc;
  const auto tau_dt = [](double tau, double dt) {
    return LowPass<double>::from_time_constant(tau, dt).code();
  };
  CHECK(tau_dt(0.0, 0.01) == Errc::invalid_argument);
  CHECK(tau_dt(-0.1, 0.01) == Errc::invalid_argument);
  CHECK(tau_dt(k_nan, 0.01) == Errc::invalid_argument);
  CHECK(tau_dt(k_inf, 0.01) == Errc::invalid_argument);
  CHECK(tau_dt(0.1, 0.0) == Errc::invalid_argument);
  CHECK(tau_dt(0.1, -1.0) == Errc::invalid_argument);
  CHECK(tau_dt(0.1, k_nan) == Errc::invalid_argument);
  CHECK(tau_dt(1e10, 1.0) == Errc::invalid_argument);  // 1e10 samples per time constant
  CHECK(tau_dt(0.1, 0.01) == Errc::ok);
  CHECK(LowPass<double>::from_alpha(0.0).code() == Errc::invalid_argument);
  CHECK(LowPass<double>::from_alpha(-0.5).code() == Errc::invalid_argument);
  CHECK(LowPass<double>::from_alpha(1.5).code() == Errc::invalid_argument);
  CHECK(LowPass<double>::from_alpha(k_nan).code() == Errc::invalid_argument);
  CHECK(LowPass<double>::from_alpha(1e-12).code() == Errc::invalid_argument);
  CHECK(LowPass<double>::from_cutoff(0.0, 0.01).code() == Errc::invalid_argument);
  CHECK(LowPass<double>::from_cutoff(k_inf, 0.01).code() == Errc::invalid_argument);
  CHECK(LowPass<double>::from_cutoff(10.0, 0.0).code() == Errc::invalid_argument);
  const auto e = LowPass<double>::from_time_constant(-0.1, 0.01);
  REQUIRE_FALSE(e.has_value());
  CHECK(e.error().message.find("tau") != std::string::npos);
}

TEST_CASE("LowPass construction errors print readable numbers and the valid range",
          "[signal][filters][low_pass]") {
  // alpha = 1e-300 is a time constant of 1e300 samples, which std::to_string prints as 301 digits.
  const auto a = LowPass<double>::from_alpha(1e-300);
  REQUIRE_FALSE(a.has_value());
  const std::string& ma = a.error().message;
  CHECK(ma.find("1e+300 samples") != std::string::npos);
  CHECK(ma.find("at most 1e9") != std::string::npos);
  CHECK(ma.size() < 200);
  const auto t = LowPass<double>::from_time_constant(1e300, 1e-3);
  REQUIRE_FALSE(t.has_value());
  CHECK(t.error().message.find("1e+303 samples") != std::string::npos);
  CHECK(t.error().message.size() < 200);
  const auto b = LowPass<double>::from_time_constant(-1e300, 1e-3);
  REQUIRE_FALSE(b.has_value());
  CHECK(b.error().message.find("got tau = -1e+300 s, dt = 0.001 s") != std::string::npos);
  const auto c = LowPass<double>::from_cutoff(-1e300, 1e-3);
  REQUIRE_FALSE(c.has_value());
  CHECK(c.error().message.find("got -1e+300 Hz") != std::string::npos);
}

TEMPLATE_TEST_CASE("LowPass holds and flags a NaN or Inf and re-initialises from the next sample",
                   "[signal][filters][low_pass][nan]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  const double bad = GENERATE(k_nan, k_inf, k_minus_inf);
  const auto component = static_cast<Eigen::Index>(GENERATE(0, 1, 5));
  LowPass<T> lp = make_alpha<T>(0.5);
  lp.push(sample<T>(4.0));
  check_output(lp.push(sample<T>(0.0)), Health::ok, 2.0, 0.0);
  check_output(lp.push(with_bad<T>(1.0, bad, component)), Health::fault, 2.0, 0.0);
  // Re-initialised from 10 (not filtered against the held 2, nor against the bad sample), not
  // settled yet: still a fault.
  check_output(lp.push(sample<T>(10.0)), Health::fault, 2.0, 0.0);
  // 10 + (6 - 10) / 2 = 8: settled (2 valid samples), ok.
  check_output(lp.push(sample<T>(6.0)), Health::ok, 8.0, 0.0);
  // push_fault and a non-finite reset_to behave like a bad sample.
  CHECK(lp.push_fault().status == Health::fault);
  CHECK(lp.reset_to(with_bad<T>(0.0, bad, component)).status == Health::fault);
  check_output(lp.output(), Health::fault, 8.0, 0.0);
  check_output(lp.reset_to(sample<T>(1.0)), Health::ok, 1.0, 0.0);
  check_output(lp.push(sample<T>(3.0)), Health::ok, 2.0, 0.0);
}

// ---------------------------------------------------------------------------------------------
// SpikeGuard

TEMPLATE_TEST_CASE("SpikeGuard rejects a single-sample spike",
                   "[signal][filters][spike_guard]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  SpikeGuard<T, 3> guard;
  check_output(guard.push(sample<T>(1.0)), Health::warming_up, 0.0, 0.0);
  check_output(guard.push(sample<T>(2.0)), Health::warming_up, 0.0, 0.0);
  check_output(guard.push(sample<T>(100.0)), Health::ok, 2.0, 0.0);  // median(1, 2, 100)
  check_output(guard.push(sample<T>(3.0)), Health::ok, 3.0, 0.0);    // median(2, 100, 3)
  check_output(guard.push(sample<T>(4.0)), Health::ok, 4.0, 0.0);    // median(100, 3, 4)
  check_output(guard.push(sample<T>(-50.0)), Health::ok, 3.0, 0.0);  // median(3, 4, -50)
  check_output(guard.push(sample<T>(5.0)), Health::ok, 4.0, 0.0);    // median(4, -50, 5)
}

TEST_CASE("SpikeGuard takes the median per component", "[signal][filters][spike_guard]") {
  SpikeGuard<Vector3, 3> guard;
  guard.push(Vector3(1.0, 9.0, 5.0));
  guard.push(Vector3(2.0, 7.0, 4.0));
  const Filtered<Vector3> out = guard.push(Vector3(3.0, 8.0, 6.0));
  CHECK(out.ok());
  CHECK(out.value == Vector3(2.0, 8.0, 5.0));  // none of the three samples

  SpikeGuard<Wrench, 3> wrench_guard;
  wrench_guard.push(Wrench{Vector3(0.0, 1.0, 2.0), Vector3(9.0, 0.0, -1.0)});
  wrench_guard.push(Wrench{Vector3(5.0, -1.0, 2.0), Vector3(3.0, 1.0, -2.0)});
  const Filtered<Wrench> w =
      wrench_guard.push(Wrench{Vector3(1.0, 0.0, 7.0), Vector3(4.0, 2.0, -3.0)});
  CHECK(w.ok());
  CHECK(w.value.force == Vector3(1.0, 0.0, 2.0));
  CHECK(w.value.torque == Vector3(4.0, 1.0, -2.0));
}

TEST_CASE("SpikeGuard of 5 removes spikes of up to 2 samples and passes steps of 3",
          "[signal][filters][spike_guard]") {
  SpikeGuard<double, 5> guard;
  for (const double x : {0.0, 0.0, 0.0, 0.0, 50.0, 50.0, 0.0, 0.0, 0.0}) {
    const Filtered<double> out = guard.push(x);
    if (out.ok()) {
      CHECK(out.value == 0.0);  // never the spike
    } else {
      CHECK(out.status == Health::warming_up);
      CHECK(std::isnan(out.value));
    }
  }
  CHECK(guard.output().ok());
  guard.reset();
  CHECK(guard.output().status == Health::warming_up);
  // A step reaches the output with a delay of (5 - 1) / 2 = 2 samples.
  double last = 0.0;
  int first_high = -1;
  const double steps[] = {0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  for (int k = 0; k < 10; ++k) {
    last = guard.push(steps[k]).value;
    if (first_high < 0 && last == 1.0) {
      first_high = k;
    }
  }
  CHECK(first_high == 7);  // step at k = 5
  CHECK(last == 1.0);
}

TEST_CASE("SpikeGuard finds the median of windows of every odd size",
          "[signal][filters][spike_guard]") {
  // A permutation of 1..N (k * 7 mod N + 1 with N not a multiple of 7) has median (N + 1) / 2;
  // windows up to 15 use the sorting network, larger ones std::nth_element.
  const auto check_window = [](auto guard, int n) {
    Filtered<double> out;
    for (int k = 0; k < n; ++k) {
      out = guard.push(static_cast<double>((k * 7) % n + 1));
    }
    CHECK(out.ok());
    const int median = n / 2 + 1;  // n odd
    CHECK(out.value == static_cast<double>(median));
  };
  check_window(SpikeGuard<double, 1>{}, 1);
  check_window(SpikeGuard<double, 3>{}, 3);
  check_window(SpikeGuard<double, 5>{}, 5);
  check_window(SpikeGuard<double, 9>{}, 9);
  check_window(SpikeGuard<double, 15>{}, 15);
  check_window(SpikeGuard<double, 17>{}, 17);
  check_window(SpikeGuard<double, 31>{}, 31);
}

TEMPLATE_TEST_CASE("SpikeGuard flags a fault until N valid samples follow a NaN or Inf",
                   "[signal][filters][spike_guard][nan]",
                   double,
                   Vector3,
                   Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  const double bad = GENERATE(k_nan, k_inf, k_minus_inf);
  const auto component = static_cast<Eigen::Index>(GENERATE(0, 1, 5));
  SpikeGuard<T, 3> guard;
  guard.push(sample<T>(1.0));
  guard.push(sample<T>(2.0));
  check_output(guard.push(sample<T>(3.0)), Health::ok, 2.0, 0.0);
  check_output(guard.push(with_bad<T>(3.0, bad, component)), Health::fault, 2.0, 0.0);
  check_output(guard.push(sample<T>(4.0)), Health::fault, 2.0, 0.0);
  check_output(guard.push(sample<T>(5.0)), Health::fault, 2.0, 0.0);
  check_output(guard.push(sample<T>(9.0)), Health::ok, 5.0, 0.0);  // median(4, 5, 9)
  CHECK(guard.push_fault().status == Health::fault);
  check_output(guard.output(), Health::fault, 5.0, 0.0);
}

// ---------------------------------------------------------------------------------------------
// StaleGuard

TEST_CASE("StaleGuard accepts consecutive samples and the first one", "[signal][filters][stale]") {
  StaleGuard g = make_guard(0, 0.03);
  CHECK(g.is_stale(0.0));  // nothing received yet
  for (std::uint32_t k = 0; k < 5; ++k) {
    const auto c = g.check(10 + k, 0.01 * k);
    CHECK(c.ok());
    CHECK(c.reason == StaleReason::none);
    CHECK(c.lost == 0);
  }
  CHECK(g.lost_total() == 0);
  CHECK(g.rejected_total() == 0);
}

TEST_CASE("StaleGuard flags a sequence gap beyond max_lost and counts the lost samples",
          "[signal][filters][stale]") {
  SECTION("no loss tolerated") {
    StaleGuard g = make_guard(0, k_inf);
    CHECK(g.check(10, 0.0).ok());
    const auto c = g.check(12, 0.02);
    CHECK(c.status == Health::fault);
    CHECK(c.reason == StaleReason::sequence_gap);
    CHECK(c.lost == 1);
    CHECK(g.check(13, 0.03).ok());  // the gap sample became the reference
    CHECK(g.lost_total() == 1);
  }
  SECTION("two lost samples tolerated") {
    StaleGuard g = make_guard(2, k_inf);
    CHECK(g.check(10, 0.0).ok());
    const auto two = g.check(13, 0.03);
    CHECK(two.ok());
    CHECK(two.lost == 2);
    const auto three = g.check(17, 0.07);
    CHECK(three.reason == StaleReason::sequence_gap);
    CHECK(three.lost == 3);
    CHECK(g.lost_total() == 5);
  }
}

TEST_CASE("StaleGuard rejects repeated and older sequence numbers without moving its reference",
          "[signal][filters][stale]") {
  StaleGuard g = make_guard(5, k_inf);
  CHECK(g.check(10, 0.0).ok());
  CHECK(g.check(12, 0.02).ok());
  const auto late = g.check(11, 0.03);  // reordered: arrived after 12
  CHECK(late.status == Health::fault);
  CHECK(late.reason == StaleReason::out_of_order);
  const auto repeat = g.check(12, 0.03);
  CHECK(repeat.reason == StaleReason::out_of_order);
  const auto next = g.check(13, 0.04);  // relative to 12, not to 11
  CHECK(next.ok());
  CHECK(next.lost == 0);
  CHECK(g.rejected_total() == 2);
  CHECK(g.lost_total() == 1);
}

TEST_CASE("StaleGuard handles uint32 sequence wraparound as the ATI RDT drivers do",
          "[signal][filters][stale]") {
  // int32(seq - last) < 1 is out of order, so 0xFFFFFFFF -> 0 is the next sample.
  SECTION("in order across the wrap") {
    StaleGuard g = make_guard(0, k_inf);
    for (const std::uint32_t seq : {0xFFFFFFFEu, 0xFFFFFFFFu, 0u, 1u, 2u}) {
      const auto c = g.check(seq, 0.0);
      CHECK(c.ok());
      CHECK(c.lost == 0);
    }
  }
  SECTION("a loss across the wrap") {
    StaleGuard g = make_guard(0, k_inf);
    CHECK(g.check(0xFFFFFFFFu, 0.0).ok());
    const auto c = g.check(1u, 0.0);  // 0 was lost
    CHECK(c.reason == StaleReason::sequence_gap);
    CHECK(c.lost == 1);
  }
  SECTION("an old packet across the wrap") {
    StaleGuard g = make_guard(0, k_inf);
    CHECK(g.check(1u, 0.0).ok());
    CHECK(g.check(0xFFFFFFFFu, 0.0).reason == StaleReason::out_of_order);  // int32 = -2
    CHECK(g.check(0u, 0.0).reason == StaleReason::out_of_order);           // int32 = -1
    CHECK(g.check(2u, 0.0).ok());
  }
  SECTION("half the sequence space ahead counts as behind") {
    StaleGuard g = make_guard(0xFFFFFFFFu, k_inf);
    CHECK(g.check(0u, 0.0).ok());
    CHECK(g.check(0x80000000u, 0.0).reason == StaleReason::out_of_order);  // int32 = INT32_MIN
    const auto far = g.check(0x7FFFFFFFu, 0.0);                            // int32 = INT32_MAX
    CHECK(far.ok());
    CHECK(far.lost == 0x7FFFFFFEu);
  }
}

TEST_CASE("StaleGuard flags time gaps and time going backwards and bad time stamps",
          "[signal][filters][stale]") {
  // Times and the limit are binary fractions, so the differences below are exact.
  StaleGuard g = make_guard(0, 0.25);
  CHECK(g.check(1, 1.0).ok());
  CHECK(g.check(2, 1.25).ok());  // exactly the limit is allowed
  const auto gap = g.check(3, 2.0);
  CHECK(gap.status == Health::fault);
  CHECK(gap.reason == StaleReason::time_gap);
  CHECK(g.check(4, 2.125).ok());  // relative to the accepted sample 3
  CHECK(g.check(5, 2.125).ok());  // equal stamps (one poll) are fine
  CHECK(g.check(6, 1.5).reason == StaleReason::time_backwards);
  CHECK(g.check(7, 1.625).ok());  // relative to the accepted sample 6
  CHECK(g.check(8, k_nan).reason == StaleReason::time_not_finite);
  CHECK(g.check(8, k_inf).reason == StaleReason::time_not_finite);
  CHECK(g.check(8, 1.75).ok());  // 8 was never accepted, so it is not out of order
  CHECK(g.rejected_total() == 2);
}

TEST_CASE("the StaleGuard watchdog says stale when no sample arrived within max_time_gap",
          "[signal][filters][stale]") {
  StaleGuard g = make_guard(0, 0.25);
  CHECK(g.is_stale(5.0));
  g.check(1, 5.0);
  CHECK_FALSE(g.is_stale(5.125));
  CHECK_FALSE(g.is_stale(5.25));
  CHECK(g.is_stale(5.375));
  CHECK(g.is_stale(k_nan));
  g.reset();
  CHECK(g.is_stale(5.0));
  CHECK(g.check(0, 0.0).ok());  // after reset, a lower sequence number starts afresh
}

TEST_CASE("the StaleGuard watchdog says stale for a current time of -Inf or +Inf",
          "[signal][filters][stale]") {
  // now - last <= max_time_gap holds for now = -Inf, and for now = +Inf with the time check
  // disabled (+Inf limit); a clock that reads Inf proves nothing fresh either way.
  StaleGuard g = make_guard(0, 0.25);
  g.check(1, 5.0);
  CHECK(g.is_stale(-k_inf));
  CHECK(g.is_stale(k_inf));
  StaleGuard unlimited = *StaleGuard::make({});
  unlimited.check(1, 5.0);
  CHECK_FALSE(unlimited.is_stale(1e300));
  CHECK(unlimited.is_stale(k_inf));
  CHECK(unlimited.is_stale(-k_inf));
  CHECK(unlimited.is_stale(k_nan));
}

TEST_CASE("StaleGuard refuses a non-positive or NaN time limit", "[signal][filters][stale]") {
  using forcesense::Errc;
  CHECK(StaleGuard::make({0, 0.0}).code() == Errc::invalid_argument);
  CHECK(StaleGuard::make({0, -1.0}).code() == Errc::invalid_argument);
  CHECK(StaleGuard::make({0, k_nan}).code() == Errc::invalid_argument);
  CHECK(StaleGuard::make({0, k_inf}).code() == Errc::ok);
  CHECK(StaleGuard::make({}).code() == Errc::ok);
  CHECK(forcesense::to_string(StaleReason::sequence_gap) == "sequence_gap");
}

TEST_CASE("a stale sample fed as push_fault makes the average a fault",
          "[signal][filters][stale][running_average]") {
  StaleGuard g = make_guard(0, k_inf);
  RunningAverage<Wrench, 2> avg;
  const std::uint32_t seqs[] = {1, 2, 4, 5, 6};
  const Health expected[] = {Health::warming_up, Health::ok, Health::fault, Health::fault,
                             Health::ok};
  for (int k = 0; k < 5; ++k) {
    const auto w = sample<Wrench>(static_cast<double>(k));
    const Filtered<Wrench> out = g.check(seqs[k], 0.0).ok() ? avg.push(w) : avg.push_fault();
    CHECK(out.status == expected[k]);
  }
  check_output(avg.output(), Health::ok, 3.5);  // samples k = 3, 4
}
