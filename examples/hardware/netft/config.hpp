/// \file
/// \brief The Net F/T's active configuration, read from its `netftapi2.xml` page: counts per
/// force and torque unit, the units, the per-axis rating and the RDT rate, converted to SI.
///
/// Field names and the ';'-separated rating list follow the public reader in
/// wshackle/atinetft_proxy (ConfigurationReader.java, derived from ATI's Java demo) and
/// shared/data/sensors/ati_netft_rdt.md: cfgcpf, cfgcpt, scfgfu, scfgtu, cfgmr, comrdtrate.
/// ATI's Ethernet Axia manual (9610-05, section 11) states that array values may be separated
/// by ';', ',' or spaces; all three are accepted. The unit spellings accepted below are not
/// confirmed against ATI manual 9620-05-NET FT: any other spelling is refused with a message,
/// never guessed.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include <forcesense/core/status.hpp>
#include <forcesense/sensors/six_axis.hpp>

#include "common/udp.hpp"

namespace forcesense::hardware::netft {

/// \brief The sensor configuration a client needs, in SI.
///
/// Invariant (as returned by `parse_netft_config`): every number finite and > 0.
struct NetFtConfig {
  double counts_per_force = 0.0;   ///< counts per N (cfgcpf divided by the unit's size in N)
  double counts_per_torque = 0.0;  ///< counts per N·m (cfgcpt divided by the unit in N·m)
  SixAxisRange range{};            ///< rating per axis (cfgmr) [N, N, N, N·m, N·m, N·m]
  double rdt_rate = 0.0;           ///< RDT output rate (comrdtrate) [Hz]
  std::string force_unit;          ///< scfgfu as the device spells it
  std::string torque_unit;         ///< scfgtu as the device spells it
};

/// \brief Size of a force unit in newtons, for the spellings accepted.
/// \param[in] unit scfgfu text: N, kN, lbf, klbf
/// \return the size [N], or `parse_error` naming the spelling
Expected<double> force_unit_in_newton(std::string_view unit);

/// \brief Size of a torque unit in newton-metres, for the spellings accepted.
/// \param[in] unit scfgtu text: Nm, N-m, Nmm, N-mm, kNm, kN-m, lbf-in, in-lbf, lbf-ft, ft-lbf
/// \return the size [N·m], or `parse_error` naming the spelling
Expected<double> torque_unit_in_newton_metre(std::string_view unit);

/// \brief Parses the `netftapi2.xml` page.
/// \param[in] xml the page
/// \return the configuration in SI, or `parse_error` naming the missing or bad element
///         (`out_of_range` for a rating or scale that is not > 0)
Expected<NetFtConfig> parse_netft_config(std::string_view xml);

/// \brief The active configuration's index (`setcfgsel`), when the page has one.
/// \param[in] xml the page
/// \return the index, or nullopt when the element is absent or not a whole number >= 0
std::optional<int> active_configuration(std::string_view xml);

/// \brief Reads the sensor's active configuration over HTTP, as ATI's Java demo does: GET
/// /netftapi2.xml, and when it names an active configuration (`setcfgsel`), GET
/// /netftapi2.xml?index=<that> and parse it (wshackle/atinetft_proxy, ConfigurationReader.java).
/// \param[in] http    the sensor's HTTP address (port 80 on a real sensor)
/// \param[in] timeout time limit per request [s]
/// \return the configuration, or the HTTP or parse error
Expected<NetFtConfig> fetch_netft_config(const SocketAddress& http, double timeout);

/// \brief Writes a minimal `netftapi2.xml` page with the elements `parse_netft_config` reads
/// (the loopback simulator serves it).
/// \param[in] counts_per_force  cfgcpf [counts per force unit]
/// \param[in] counts_per_torque cfgcpt [counts per torque unit]
/// \param[in] force_unit        scfgfu
/// \param[in] torque_unit       scfgtu
/// \param[in] rating            cfgmr, six values in those units
/// \param[in] rdt_rate          comrdtrate [Hz]
/// \return the page
std::string make_netft_config_xml(double counts_per_force,
                                  double counts_per_torque,
                                  std::string_view force_unit,
                                  std::string_view torque_unit,
                                  const std::array<double, 6>& rating,
                                  double rdt_rate);

}  // namespace forcesense::hardware::netft
