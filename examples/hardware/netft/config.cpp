#include "netft/config.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <system_error>

#include <forcesense/core/units.hpp>

#include "common/http.hpp"

namespace forcesense::hardware::netft {

namespace {

// Joins pieces by appending: GCC 12 at -O3 reports a false -Wrestrict inside libstdc++ for
// `"literal" + std::string&&` (GCC bug 105329), so the XML text is never built that way.
std::string concat(std::initializer_list<std::string_view> pieces) {
  std::size_t size = 0;
  for (const std::string_view p : pieces) {
    size += p.size();
  }
  std::string out;
  out.reserve(size);
  for (const std::string_view p : pieces) {
    out += p;
  }
  return out;
}

bool is_space(char c) noexcept {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_space(s.front())) {
    s.remove_prefix(1);
  }
  while (!s.empty() && is_space(s.back())) {
    s.remove_suffix(1);
  }
  return s;
}

// The text of the first <tag>...</tag>, trimmed; nullopt when absent.
std::optional<std::string_view> element(std::string_view xml, std::string_view tag) {
  const std::string open = concat({"<", tag, ">"});
  const std::string close = concat({"</", tag, ">"});
  const std::size_t a = xml.find(open);
  if (a == std::string_view::npos) {
    return std::nullopt;
  }
  const std::size_t from = a + open.size();
  const std::size_t b = xml.find(close, from);
  if (b == std::string_view::npos) {
    return std::nullopt;
  }
  return trim(xml.substr(from, b - from));
}

// A whole number or decimal, nothing else.
std::optional<double> number(std::string_view s) noexcept {
  s = trim(s);
  if (s.empty()) {
    return std::nullopt;
  }
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

Error missing(std::string_view tag) {
  return make_error(Errc::parse_error, "netftapi2.xml: no <" + std::string(tag) +
                                           "> element; is this the Net F/T's netftapi2.xml?");
}

Expected<double> positive(std::string_view xml, std::string_view tag) {
  const auto text = element(xml, tag);
  if (!text) {
    return missing(tag);
  }
  const auto v = number(*text);
  if (!v) {
    return make_error(Errc::parse_error, "netftapi2.xml: <" + std::string(tag) + "> '" +
                                             std::string(*text) + "' is not a number");
  }
  if (!(*v > 0.0)) {
    return make_error(Errc::out_of_range, "netftapi2.xml: <" + std::string(tag) + "> is " +
                                              std::string(*text) + "; it must be > 0");
  }
  return *v;
}

}  // namespace

Expected<double> force_unit_in_newton(std::string_view unit) {
  if (unit == "N") {
    return 1.0;
  }
  if (unit == "kN") {
    return 1000.0;
  }
  if (unit == "lbf") {
    return units::from_lbf(1.0);
  }
  if (unit == "klbf") {
    return units::from_lbf(1000.0);
  }
  return make_error(Errc::parse_error, "netftapi2.xml: force unit '" + std::string(unit) +
                                           "' is not one of N, kN, lbf, klbf; set the sensor's "
                                           "configuration to N");
}

Expected<double> torque_unit_in_newton_metre(std::string_view unit) {
  if (unit == "Nm" || unit == "N-m") {
    return 1.0;
  }
  if (unit == "Nmm" || unit == "N-mm") {
    return 1e-3;
  }
  if (unit == "kNm" || unit == "kN-m") {
    return 1000.0;
  }
  if (unit == "lbf-in" || unit == "in-lbf") {
    return units::from_inlbf(1.0);
  }
  if (unit == "lbf-ft" || unit == "ft-lbf") {
    return units::from_inlbf(12.0);
  }
  return make_error(Errc::parse_error, "netftapi2.xml: torque unit '" + std::string(unit) +
                                           "' is not one of Nm, Nmm, kNm, lbf-in, lbf-ft; set "
                                           "the sensor's configuration to Nm");
}

Expected<NetFtConfig> parse_netft_config(std::string_view xml) {
  NetFtConfig c;
  const auto fu = element(xml, "scfgfu");
  if (!fu) {
    return missing("scfgfu");
  }
  const auto tu = element(xml, "scfgtu");
  if (!tu) {
    return missing("scfgtu");
  }
  const auto force_unit = force_unit_in_newton(*fu);
  if (!force_unit) {
    return force_unit.error();
  }
  const auto torque_unit = torque_unit_in_newton_metre(*tu);
  if (!torque_unit) {
    return torque_unit.error();
  }
  const auto cpf = positive(xml, "cfgcpf");
  if (!cpf) {
    return cpf.error();
  }
  const auto cpt = positive(xml, "cfgcpt");
  if (!cpt) {
    return cpt.error();
  }
  const auto rate = positive(xml, "comrdtrate");
  if (!rate) {
    return rate.error();
  }
  const auto mr = element(xml, "cfgmr");
  if (!mr) {
    return missing("cfgmr");
  }
  std::size_t axis = 0;
  std::string_view rest = *mr;
  while (!rest.empty()) {
    const std::size_t cut = rest.find_first_of(";, \t\r\n");
    const std::string_view field = rest.substr(0, cut);
    rest = cut == std::string_view::npos ? std::string_view{} : rest.substr(cut + 1);
    if (trim(field).empty()) {
      continue;  // separators in a row ("1; 2")
    }
    if (axis == 6) {
      return make_error(Errc::parse_error,
                        "netftapi2.xml: <cfgmr> '" + std::string(*mr) + "' has more than 6 values");
    }
    const auto v = number(field);
    if (!v) {
      return make_error(Errc::parse_error, "netftapi2.xml: <cfgmr> value '" + std::string(field) +
                                               "' is not a number");
    }
    if (!(*v > 0.0)) {
      return make_error(Errc::out_of_range,
                        "netftapi2.xml: <cfgmr> rating of axis " + std::to_string(axis) +
                            " ([Fx Fy Fz Tx Ty Tz] order) is " + std::string(field) +
                            "; it must be > 0 (a zero rating leaves saturation unchecked)");
    }
    c.range.limit_fn[axis] = *v * (axis < 3 ? *force_unit : *torque_unit);
    ++axis;
  }
  if (axis != 6) {
    return make_error(Errc::parse_error, "netftapi2.xml: <cfgmr> '" + std::string(*mr) + "' has " +
                                             std::to_string(axis) +
                                             " values; expected 6 (Fx Fy Fz Tx Ty Tz)");
  }
  c.counts_per_force = *cpf / *force_unit;
  c.counts_per_torque = *cpt / *torque_unit;
  c.rdt_rate = *rate;
  c.force_unit = std::string(*fu);
  c.torque_unit = std::string(*tu);
  return c;
}

std::optional<int> active_configuration(std::string_view xml) {
  const auto text = element(xml, "setcfgsel");
  if (!text) {
    return std::nullopt;
  }
  int v = 0;
  const auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), v);
  if (text->empty() || ec != std::errc{} || end != text->data() + text->size() || v < 0) {
    return std::nullopt;
  }
  return v;
}

Expected<NetFtConfig> fetch_netft_config(const SocketAddress& http, double timeout) {
  auto page = http_get(http, "/netftapi2.xml", timeout);
  if (!page) {
    return page.error();
  }
  if (const auto index = active_configuration(*page)) {
    page = http_get(http, "/netftapi2.xml?index=" + std::to_string(*index), timeout);
    if (!page) {
      return page.error();
    }
  }
  return parse_netft_config(*page);
}

std::string make_netft_config_xml(double counts_per_force,
                                  double counts_per_torque,
                                  std::string_view force_unit,
                                  std::string_view torque_unit,
                                  const std::array<double, 6>& rating,
                                  double rdt_rate) {
  const auto num = [](double v) {
    std::array<char, 64> buf{};
    std::snprintf(buf.data(), buf.size(), "%.17g", v);
    return std::string(buf.data());
  };
  std::string mr;
  for (std::size_t i = 0; i < 6; ++i) {
    if (i != 0) {
      mr += ';';
    }
    mr += num(rating[i]);
  }
  return concat(
      {"<?xml version=\"1.0\"?>\n<netft>\n<cfgcpf>", num(counts_per_force), "</cfgcpf>\n<cfgcpt>",
       num(counts_per_torque), "</cfgcpt>\n<scfgfu>", force_unit, "</scfgfu>\n<scfgtu>",
       torque_unit, "</scfgtu>\n<cfgmr>", mr, "</cfgmr>\n<comrdtrate>", num(rdt_rate),
       "</comrdtrate>\n<runstat>0x00000000</runstat>\n<setcfgsel>0</setcfgsel>\n</netft>\n"});
}

}  // namespace forcesense::hardware::netft
