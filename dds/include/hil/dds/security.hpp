#pragma once
// DDS Security (OMG DDS Security 1.1, the builtin plugins of both vendors): who may write what.
//
// A secured run authenticates every participant against one identity CA (PKI-DH), encrypts
// discovery, liveliness and every sample (AES-GCM-GMAC), and lets each participant publish only
// the topics its role's signed permissions name (Access-Permissions). A participant without a
// certificate is not matched at all; one whose permissions do not name a topic has its writer
// refused locally and, should it lie to its own plugin, is refused by every remote reader.
//
// The layout of a security folder (`hil security init DIR` makes one, deploy/security/README.md):
//   DIR/identity_ca.pem  DIR/permissions_ca.pem  DIR/governance.p7s
//   DIR/<identity>/cert.pem  DIR/<identity>/key.pem  DIR/<identity>/permissions.p7s
// Private keys of the two CAs stay in DIR/ca/, which a host running only nodes does not need.

#include "hil/dds/wire.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hil::dds {

// The highest domain a secured run may use (Cyclone DDS's access control stops at 230).
inline constexpr int kLastSecuredDomain = 230;

// The files one participant hands its vendor's plugins (absolute paths).
struct SecurityFiles {
  std::filesystem::path identity_ca;
  std::filesystem::path identity_certificate;
  std::filesystem::path private_key;
  std::filesystem::path permissions_ca;
  std::filesystem::path governance;
  std::filesystem::path permissions;
};

// The files of `identity` in `dir`; throws std::runtime_error naming the first one missing and
// how to make them.
[[nodiscard]] SecurityFiles security_files(const std::filesystem::path& dir, std::string_view identity);

// One identity of a security folder and what its permissions let it publish and read.
struct SecurityIdentity {
  std::string name;                     // folder name and certificate common name (CN=hil-<name>)
  std::vector<std::string> publish;     // topic names
  std::vector<std::string> subscribe;
};

// Every role of the bench, named as wire::role_name names them ("tool" is the user's tools and
// the live view). Only controllers write torque commands; only the plant writes joint states
// and truth; only the planner writes trajectory chunks; the supervisor, and the user's tools
// (`hil swap`, `hil stop`, `hil inject`, the view's buttons), write run control and wrenches.
[[nodiscard]] const std::vector<SecurityIdentity>& security_identities();
[[nodiscard]] const SecurityIdentity& security_identity(std::string_view name);  // throws, listing them

// The identity a process of `role` uses unless told otherwise.
[[nodiscard]] std::string_view default_security_identity(wire::NodeRole role);

// The certificate subject of an identity, as the permissions document names it.
[[nodiscard]] std::string security_subject(std::string_view identity);

// Unsigned documents (the CA signs them as S/MIME): domains 0..kLastSecuredDomain, no
// unauthenticated participant, join, read and write access control on every topic, discovery,
// liveliness and data encrypted.
[[nodiscard]] std::string governance_xml();
[[nodiscard]] std::string permissions_xml(const SecurityIdentity& identity);

}  // namespace hil::dds
