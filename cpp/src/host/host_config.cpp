#include "telesar/host/host_config.hpp"

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

namespace telesar::host {

namespace {
void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("HostConfig." + field + ": " + what);
}
bool finite_nonzero(double x) { return std::isfinite(x) && x != 0.0; }
std::string hex(std::uint32_t v) {
  static const char* digits = "0123456789ABCDEF";
  std::string s = "0x";
  for (int shift = 8; shift >= 0; shift -= 4) s += digits[(v >> shift) & 0xF];
  return s;
}
}  // namespace

namespace {

// The ids a configuration uses, collected while its drives are checked.
struct Used {
  std::set<std::pair<int, int>> nodes;           // CiA 402 nodes per port
  std::set<std::pair<int, std::uint32_t>> ids;   // Damiao ids per port
  std::set<int> damiao_ports, cia402_ports;
};

void validate_damiao(const DriveConfig& d, const std::string& w, Used& used) {
  used.damiao_ports.insert(d.port);
  for (std::uint32_t id : {d.can_id, d.master_id}) {
    require(id >= 1 && id < 0x7FF, w + ".can_id/master_id", "must be 11-bit ids in [1, 0x7FE]");
    require(used.ids.insert({d.port, id}).second, w + ".can_id/master_id", "id " + hex(id) + " used twice on one port");
  }
  for (double x : {d.p_max, d.v_max, d.t_max})
    require(std::isfinite(x) && x > 0, w + ".p_max/v_max/t_max", "must be finite and > 0");
  require(d.direction == 1.0 || d.direction == -1.0, w + ".direction", "must be +1 or -1");
  require(std::isfinite(d.zero_offset), w + ".zero_offset", "must be finite");
}

void validate_cia402(const DriveConfig& d, const std::string& w, int host_node_id, Used& used) {
  used.cia402_ports.insert(d.port);
  require(d.node_id >= 1 && d.node_id <= 127, w + ".node_id", "must be in [1, 127]");
  require(d.node_id != host_node_id, w + ".node_id", "is the host's node id");
  require(used.nodes.insert({d.port, d.node_id}).second, w + ".node_id", "node used twice on one port");
  require(finite_nonzero(d.rad_per_count), w + ".rad_per_count", "must be finite and non-zero");
  require(finite_nonzero(d.rad_s_per_unit), w + ".rad_s_per_unit", "must be finite and non-zero");
  require(finite_nonzero(d.nm_per_mille), w + ".nm_per_mille", "must be finite and non-zero");
  require(std::isfinite(d.zero_offset), w + ".zero_offset", "must be finite");
}

void validate_ft(const HostConfig& c, const Used& used) {
  if (c.ft.port < 0) return;
  const int nports = static_cast<int>(c.ports.size());
  require(c.ft.port < nports, "ft.port", "must index ports or be -1 (no sensor)");
  require(!used.damiao_ports.count(c.ft.port), "ft.port", "is a Damiao port: the sensor needs a port of its own");
  require(c.ft.force_id > 0 && c.ft.force_id < 0x800 && c.ft.torque_id > 0 && c.ft.torque_id < 0x800 &&
              c.ft.force_id != c.ft.torque_id,
          "ft.force_id/torque_id", "must be two distinct 11-bit ids");
  for (const DriveConfig& d : c.drives)
    if (d.port == c.ft.port)
      for (std::uint32_t base : {0x080u, 0x180u, 0x280u, 0x700u})
        require(c.ft.force_id != base + d.node_id && c.ft.torque_id != base + d.node_id, "ft.force_id/torque_id",
                "collides with node " + std::to_string(d.node_id) + "'s id " + hex(base + d.node_id));
  require(std::isfinite(c.ft.force_scale) && c.ft.force_scale > 0, "ft.force_scale", "must be finite and > 0");
  require(std::isfinite(c.ft.torque_scale) && c.ft.torque_scale > 0, "ft.torque_scale", "must be finite and > 0");
}

}  // namespace

void validate_host_config(const HostConfig& c, int dof) {
  const int nports = static_cast<int>(c.ports.size());
  require(nports > 0, "ports", "at least one port is needed");
  for (int p = 0; p < nports; ++p)
    require(c.ports[p].fd >= 0, "ports[" + std::to_string(p) + "].fd", "must be an open file descriptor");
  require(
      static_cast<int>(c.drives.size()) == dof, "drives",
      "one drive per joint: the arm has " + std::to_string(dof) + " joints, got " + std::to_string(c.drives.size()));
  Used used;
  for (int i = 0; i < dof; ++i) {
    const DriveConfig& d = c.drives[i];
    const std::string w = "drives[" + std::to_string(i) + "]";
    require(d.port >= 0 && d.port < nports, w + ".port", "must index ports (0.." + std::to_string(nports - 1) + ")");
    if (d.protocol == Protocol::kDamiao) validate_damiao(d, w, used);
    else validate_cia402(d, w, c.host_node_id, used);
  }
  for (int p : used.damiao_ports)
    require(!used.cia402_ports.count(p), "drives", "port " + std::to_string(p) + " mixes Damiao and CiA 402 drives");
  if (!used.damiao_ports.empty())
    require(std::isfinite(c.hold_deflection) && c.hold_deflection > 0, "hold_deflection",
            "must be finite and > 0 rad with Damiao drives (they have no brakes)");
  validate_ft(c, used);
  require(c.host_node_id >= 1 && c.host_node_id <= 127, "host_node_id", "must be in [1, 127]");
  require(c.heartbeat_every >= 1, "heartbeat_every", "must be >= 1 tick");
  require(c.heartbeat_lost_ticks >= 1, "heartbeat_lost_ticks", "must be >= 1 tick");
  require(std::isfinite(c.dt) && c.dt > 0, "dt", "must be finite and > 0 s");
  require(c.first_cycle >= 0, "first_cycle", "must be >= 0");
  require(c.ring_capacity >= 2 && c.ring_capacity <= (1 << 24), "ring_capacity", "must be in [2, 2^24] records");
}

}  // namespace telesar::host
