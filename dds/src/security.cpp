#include "hil/dds/security.hpp"

#include "hil/dds/topics.hpp"

#include <sstream>
#include <stdexcept>

namespace hil::dds {

namespace fs = std::filesystem;

namespace {

// Domains a secured participant may join: Cyclone DDS 0.10's access-control parser refuses a
// governance or permissions document naming a domain above 230 (the port mapping allows 232).
constexpr int kFirstDomain = 0;
constexpr int kLastDomain = kLastSecuredDomain;

std::string domains_xml(const char* indent) {
  std::ostringstream o;
  o << indent << "<domains><id_range><min>" << kFirstDomain << "</min><max>" << kLastDomain
    << "</max></id_range></domains>\n";
  return o.str();
}

std::string topics_xml(const std::vector<std::string>& topics, const char* indent) {
  std::ostringstream o;
  o << indent << "<topics>\n";
  for (const auto& t : topics) o << indent << "  <topic>" << t << "</topic>\n";
  o << indent << "</topics>\n";
  return o.str();
}

std::string name(std::string_view topic) { return std::string(topic); }

}  // namespace

SecurityFiles security_files(const fs::path& dir, std::string_view identity) {
  const fs::path root = fs::absolute(dir);
  const fs::path own = root / std::string(identity);
  SecurityFiles f{root / "identity_ca.pem", own / "cert.pem",          own / "key.pem",
                  root / "permissions_ca.pem", root / "governance.p7s", own / "permissions.p7s"};
  for (const fs::path* p : {&f.identity_ca, &f.identity_certificate, &f.private_key, &f.permissions_ca,
                            &f.governance, &f.permissions}) {
    if (!fs::is_regular_file(*p)) {
      throw std::runtime_error("security: " + p->string() + " is missing: the security folder " + root.string() +
                               " has no identity '" + std::string(identity) +
                               "' (make one with `./hil security init " + root.string() + "`)");
    }
  }
  return f;
}

const std::vector<SecurityIdentity>& security_identities() {
  using namespace topics;
  // Every participant reads run control (dds::Node) and writes its status.
  static const std::vector<SecurityIdentity> identities{
      {"plant",
       {name(joint_state.name), name(plant_truth.name), name(node_status.name)},
       {name(torque_command.name), name(contact_wrench.name), name(run_control.name)}},
      {"controller",
       {name(torque_command.name), name(node_status.name)},
       {name(joint_state.name), name(trajectory.name), name(run_control.name)}},
      {"planner",
       {name(trajectory.name), name(node_status.name)},
       {name(node_status.name), name(run_control.name)}},
      {"supervisor",
       {name(run_control.name), name(contact_wrench.name), name(node_status.name)},
       {name(node_status.name), name(plant_truth.name), name(trajectory.name), name(torque_command.name),
        name(contact_wrench.name), name(run_control.name)}},
      {"tool",
       {name(run_control.name), name(contact_wrench.name), name(node_status.name)},
       {name(node_status.name), name(plant_truth.name), name(trajectory.name), name(torque_command.name),
        name(contact_wrench.name), name(run_control.name)}},
  };
  return identities;
}

const SecurityIdentity& security_identity(std::string_view wanted) {
  std::string known;
  for (const auto& i : security_identities()) {
    if (i.name == wanted) return i;
    known += (known.empty() ? "" : ", ") + i.name;
  }
  throw std::invalid_argument("security identity '" + std::string(wanted) + "': expected one of " + known);
}

std::string_view default_security_identity(wire::NodeRole role) { return wire::role_name(role); }

std::string security_subject(std::string_view identity) { return "CN=hil-" + std::string(identity); }

std::string governance_xml() {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
       "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
       "  <domain_access_rules>\n"
       "    <domain_rule>\n"
    << domains_xml("      ")
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
       "      <topic_access_rules>\n"
       "        <topic_rule>\n"
       "          <topic_expression>*</topic_expression>\n"
       "          <enable_discovery_protection>true</enable_discovery_protection>\n"
       "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
       "          <enable_read_access_control>true</enable_read_access_control>\n"
       "          <enable_write_access_control>true</enable_write_access_control>\n"
       "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
       "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
       "        </topic_rule>\n"
       "      </topic_access_rules>\n"
       "    </domain_rule>\n"
       "  </domain_access_rules>\n"
       "</dds>\n";
  return o.str();
}

std::string permissions_xml(const SecurityIdentity& identity) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
       "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
       "  <permissions>\n"
       "    <grant name=\"hil-"
    << identity.name << "\">\n"
    << "      <subject_name>" << security_subject(identity.name) << "</subject_name>\n"
    << "      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-12-31T23:59:59</not_after>"
       "</validity>\n"
       "      <allow_rule>\n"
    << domains_xml("        ");
  if (!identity.publish.empty()) o << "        <publish>\n" << topics_xml(identity.publish, "          ") << "        </publish>\n";
  if (!identity.subscribe.empty()) {
    o << "        <subscribe>\n" << topics_xml(identity.subscribe, "          ") << "        </subscribe>\n";
  }
  o << "      </allow_rule>\n"
       "      <default>DENY</default>\n"
       "    </grant>\n"
       "  </permissions>\n"
       "</dds>\n";
  return o.str();
}

}  // namespace hil::dds
