#include "rrc/telemetry.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>

#include <forcesense/core/units.hpp>

namespace forcesense::hardware::rrc {

namespace {

constexpr std::size_t min_fields = 2 + 2 * joints;  // seq, t, q1..q7, c1..c7
constexpr std::size_t max_fields = min_fields + 1;  // optional status

bool is_blank(char c) noexcept {
  return c == ' ' || c == '\t';
}

bool parse_double(std::string_view s, double& v) noexcept {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc{} && end == s.data() + s.size();
}

template <class Int>
bool parse_int(std::string_view s, Int& v, int base = 10) noexcept {
  if (s.empty() || s.front() == '+') {
    return false;
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, base);
  return ec == std::errc{} && end == s.data() + s.size();
}

LineParse fail(LineError e, int field) noexcept {
  LineParse p;
  p.error = e;
  p.field = field;
  return p;
}

}  // namespace

std::string_view to_string(LineError e) noexcept {
  switch (e) {
    case LineError::none:
      return "none";
    case LineError::comment:
      return "comment";
    case LineError::too_long:
      return "too_long";
    case LineError::too_few_fields:
      return "too_few_fields";
    case LineError::too_many_fields:
      return "too_many_fields";
    case LineError::bad_sequence:
      return "bad_sequence";
    case LineError::not_a_number:
      return "not_a_number";
    case LineError::not_finite:
      return "not_finite";
    case LineError::count_not_integer:
      return "count_not_integer";
    case LineError::count_out_of_range:
      return "count_out_of_range";
    case LineError::bad_status:
      return "bad_status";
  }
  return "unknown";
}

LineParse parse_line(std::string_view text) noexcept {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  if (text.size() > max_line_length) {
    return fail(LineError::too_long, 0);
  }
  std::size_t start = 0;
  while (start < text.size() && is_blank(text[start])) {
    ++start;
  }
  if (start == text.size() || text[start] == '#') {
    return fail(LineError::comment, 0);
  }
  std::array<std::string_view, max_fields + 1> field{};
  std::size_t n = 0;
  std::size_t i = start;
  while (i < text.size()) {
    while (i < text.size() && is_blank(text[i])) {
      ++i;
    }
    if (i == text.size()) {
      break;
    }
    std::size_t j = i;
    while (j < text.size() && !is_blank(text[j])) {
      ++j;
    }
    if (n == field.size()) {  // the first field past the format is at fault, however many follow
      return fail(LineError::too_many_fields, static_cast<int>(max_fields + 1));
    }
    field[n++] = text.substr(i, j - i);
    i = j;
  }
  if (n < min_fields) {
    return fail(LineError::too_few_fields, static_cast<int>(n));
  }
  if (n > max_fields) {
    return fail(LineError::too_many_fields, static_cast<int>(max_fields + 1));
  }
  LineParse p;
  if (!parse_int(field[0], p.line.sequence)) {
    return fail(LineError::bad_sequence, 1);
  }
  // Time stamp and angles: finite numbers.
  for (std::size_t k = 1; k < 2 + static_cast<std::size_t>(joints); ++k) {
    double v = 0.0;
    if (!parse_double(field[k], v)) {
      return fail(LineError::not_a_number, static_cast<int>(k + 1));
    }
    if (!std::isfinite(v)) {
      return fail(LineError::not_finite, static_cast<int>(k + 1));
    }
    if (k == 1) {
      p.line.stamp = v;
    } else {
      p.line.q(static_cast<Eigen::Index>(k - 2)) = v;
    }
  }
  // Counts: plain integers within int32.
  for (std::size_t k = 2 + joints; k < min_fields; ++k) {
    std::int64_t c = 0;
    if (!parse_int(field[k], c)) {
      double v = 0.0;
      if (parse_double(field[k], v)) {
        return fail(std::isfinite(v) && std::abs(v) >= 2147483648.0 ? LineError::count_out_of_range
                                                                    : LineError::count_not_integer,
                    static_cast<int>(k + 1));
      }
      // Too many digits for int64 parse as a number above: only text gets here.
      return fail(LineError::not_a_number, static_cast<int>(k + 1));
    }
    if (c >= 2147483648LL || c <= -2147483648LL) {
      return fail(LineError::count_out_of_range, static_cast<int>(k + 1));
    }
    p.line.counts(static_cast<Eigen::Index>(k - 2 - joints)) = static_cast<double>(c);
  }
  if (n == max_fields) {
    std::string_view s = field[min_fields];
    const bool hex = s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X');
    if (hex) {
      s.remove_prefix(2);
    }
    if (!parse_int(s, p.line.status, hex ? 16 : 10)) {
      return fail(LineError::bad_status, static_cast<int>(max_fields));
    }
  }
  p.error = LineError::none;
  p.field = 0;
  return p;
}

std::size_t format_line(const TelemetryLine& line, std::span<char> out) noexcept {
  std::size_t used = 0;
  const auto put = [&](const char* fmt, auto v) {
    if (used >= out.size()) {
      used = out.size() + 1;
      return;
    }
    const int n = std::snprintf(out.data() + used, out.size() - used, fmt, v);
    used = n < 0 ? out.size() + 1 : used + static_cast<std::size_t>(n);
  };
  put("%u", static_cast<unsigned>(line.sequence));
  put(" %.6f", line.stamp);
  for (Eigen::Index j = 0; j < joints; ++j) {
    put(" %.9f", line.q(j));
  }
  for (Eigen::Index j = 0; j < joints; ++j) {
    put(" %.0f", line.counts(j));
  }
  if (line.status != 0) {
    put(" 0x%08x", static_cast<unsigned>(line.status));
  }
  put("%s", "\n");
  if (used >= out.size() || used > max_line_length + 1) {
    return 0;
  }
  return used;
}

JointTorqueCalibration<joints> thesis_calibration() noexcept {
  // Thesis Table 6-1 (shared/data/thesis/rrc_k1207i_torque_sensor_calibration.csv):
  // gain [in·lbf per count], offset [in·lbf]; joint 7 not calibrated (placeholder -1, 0).
  constexpr std::array<double, joints> gain_inlb{-1.3, -1.23, -1.376, -1.337, -1.55, -1.55, -1.0};
  constexpr std::array<double, joints> offset_inlb{-150.0, 120.0, -13.0, 40.0, -18.0, 2.5, 0.0};
  JointTorqueCalibration<joints> c;
  for (std::size_t j = 0; j < static_cast<std::size_t>(joints); ++j) {
    c.gain(static_cast<Eigen::Index>(j)) = units::from_inlbf(gain_inlb[j]);
    c.offset(static_cast<Eigen::Index>(j)) = units::from_inlbf(offset_inlb[j]);
  }
  return c;
}

Expected<TelemetryDecoder> TelemetryDecoder::make(const JointTorqueCalibration<joints>& calibration,
                                                  const StaleGuardConfig& guard) {
  if (!calibration.gain.allFinite() || !calibration.offset.allFinite()) {
    return make_error(Errc::not_finite, "RRC telemetry: calibration holds NaN or Inf");
  }
  auto g = StaleGuard::make(guard);
  if (!g) {
    return g.error();
  }
  return TelemetryDecoder(calibration, *g);
}

RrcSample TelemetryDecoder::decode(const TelemetryLine& line) noexcept {
  RrcSample s;
  s.q = line.q;
  s.torque.value = calibration_.torque(line.counts);
  s.torque.stamp = line.stamp;
  s.torque.sequence = line.sequence;
  last_ = guard_.check(line.sequence, line.stamp);
  if (!last_.ok()) {
    s.torque.status.set(HealthFlag::stale);
  }
  if (line.status != 0) {
    s.torque.status.set(HealthFlag::device_fault);
  }
  return s;
}

RrcSample TelemetryDecoder::bad_line(double stamp) noexcept {
  RrcSample s;
  s.q.setConstant(std::numeric_limits<double>::quiet_NaN());
  s.torque.value.setConstant(std::numeric_limits<double>::quiet_NaN());
  s.torque.stamp = stamp;
  s.torque.status.set(HealthFlag::device_fault);
  s.torque.status.set(HealthFlag::not_finite);
  return s;
}

std::string_view LineReader::next(bool& eof) noexcept {
  eof = false;
  if (std::fgets(buffer_.data(), static_cast<int>(buffer_.size()), file_) == nullptr) {
    eof = true;
    return {};
  }
  ++line_number_;
  std::size_t n = std::strlen(buffer_.data());
  const bool complete = n > 0 && buffer_[n - 1] == '\n';
  if (!complete && n == buffer_.size() - 1) {
    // Longer than the buffer: skip the rest of the line; what is returned parses as too_long.
    int c = 0;
    while ((c = std::fgetc(file_)) != EOF && c != '\n') {
    }
  }
  while (n > 0 && (buffer_[n - 1] == '\n' || buffer_[n - 1] == '\r')) {
    --n;
  }
  return {buffer_.data(), n};
}

Expected<UdpLineReceiver> UdpLineReceiver::bind(const SocketAddress& local) {
  auto s = UdpSocket::bind(local);
  if (!s) {
    return s.error();
  }
  return UdpLineReceiver(std::move(*s));
}

bool UdpLineReceiver::next(std::string_view& line) noexcept {
  const Datagram d = socket_.receive(buffer_);
  if (d.status != ReceiveStatus::datagram) {
    return false;
  }
  // A datagram longer than the buffer keeps buffer-size characters: parses as too_long.
  line = std::string_view(reinterpret_cast<const char*>(buffer_.data()), d.stored);
  return true;
}

}  // namespace forcesense::hardware::rrc
