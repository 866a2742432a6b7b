// A secured run's folder: made once, and its permissions brought up to this version's grants
// (signed again with the folder's own CA) where an earlier version wrote other ones.

#include "hil/dds/security.hpp"
#include "hil/supervisor/security_folder.hpp"
#include "hil/supervisor/subprocess.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// What openssl finds signed in the S/MIME document, verified against the folder's permissions CA.
std::string verified_content(const fs::path& dir, const fs::path& signed_document) {
  const fs::path out = dir / "verified.xml";
  hil::supervisor::Subprocess verify({"/usr/bin/openssl", "smime", "-verify", "-text", "-in", signed_document.string(),
                                      "-CAfile", (dir / "permissions_ca.pem").string(), "-out", out.string()});
  if (verify.wait(30s).value_or(-1) != 0) return "openssl smime -verify failed: " + verify.transcript();
  std::string text = read_text(out);
  std::erase(text, '\r');  // S/MIME signs the text with CRLF line ends
  return text;
}

TEST(SecurityFolder, PermissionsOfAnEarlierVersionAreSignedAgainAsThisVersionGrantsThem) {
  const fs::path dir = fs::temp_directory_path() / ("hil-security-folder-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  EXPECT_EQ(hil::supervisor::ensure_security_folder(dir), "");
  const hil::dds::SecurityIdentity& planner = hil::dds::security_identity("planner");
  const std::string granted = hil::dds::permissions_xml(planner);
  EXPECT_EQ(read_text(dir / "planner" / "permissions.xml"), granted);
  EXPECT_EQ(hil::supervisor::ensure_security_folder(dir), "");  // nothing to renew

  // An earlier version let the planner read joint states: its documents say so.
  std::string earlier = granted;
  const std::string reads = "<subscribe>";
  ASSERT_NE(earlier.find(reads), std::string::npos);
  earlier.insert(earlier.find(reads) + reads.size(), "<topics><topic>hil/joint_state</topic></topics>");
  std::ofstream(dir / "planner" / "permissions.xml") << earlier;
  const std::string identity_ca = read_text(dir / "identity_ca.pem");

  const std::string said = hil::supervisor::ensure_security_folder(dir);
  EXPECT_NE(said.find("planner's permissions in " + dir.string() + " were an earlier version's: signed again"),
            std::string::npos)
      << said;
  EXPECT_EQ(said.find("controller"), std::string::npos) << said;
  EXPECT_EQ(read_text(dir / "planner" / "permissions.xml"), granted);
  EXPECT_EQ(verified_content(dir, dir / "planner" / "permissions.p7s"), granted);
  EXPECT_EQ(read_text(dir / "identity_ca.pem"), identity_ca);  // the same CA: other hosts' folders stay valid
  fs::remove_all(dir);
}

}  // namespace
