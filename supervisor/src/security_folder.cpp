#include "hil/supervisor/security_folder.hpp"

#include "hil/dds/security.hpp"
#include "hil/supervisor/subprocess.hpp"

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace hil::supervisor {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

constexpr const char* kOpenssl = "/usr/bin/openssl";
constexpr const char* kDays = "3650";

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) throw std::runtime_error("security: cannot write " + file.string());
}

// openssl with the given arguments; its messages go to ca/openssl.log, whose tail a failure shows.
void openssl(const fs::path& dir, std::vector<std::string> args) {
  args.insert(args.begin(), kOpenssl);
  const fs::path log = dir / "ca" / "openssl.log";
  Subprocess::Options o;
  o.capture_stdout = false;
  o.stderr_file = log.string();
  o.new_process_group = false;
  Subprocess p(args, o);
  const std::optional<int> status = p.wait(60s);
  if (status && *status == 0) return;
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  std::string what = text.str();
  if (what.size() > 600) what = what.substr(what.size() - 600);
  std::string line;
  for (const auto& a : args) line += (line.empty() ? "" : " ") + a;
  throw std::runtime_error("security: `" + line + "` failed" +
                           (status ? " with status " + std::to_string(*status) : std::string(" (timed out)")) +
                           ": " + what);
}

void make_ca(const fs::path& dir, const std::string& name, const std::string& subject) {
  openssl(dir, {"req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-sha256",
                "-days", kDays, "-subj", subject, "-keyout", (dir / "ca" / (name + "_key.pem")).string(), "-out",
                (dir / (name + ".pem")).string()});
}

// S/MIME clear-signed with the permissions CA: the form both vendors' access-control plugins read.
void sign(const fs::path& dir, const fs::path& document, const fs::path& signed_document) {
  openssl(dir, {"smime", "-sign", "-text", "-in", document.string(), "-out", signed_document.string(), "-signer",
                (dir / "permissions_ca.pem").string(), "-inkey", (dir / "ca" / "permissions_ca_key.pem").string()});
}

}  // namespace

bool security_folder_complete(const fs::path& dir) {
  try {
    for (const auto& id : dds::security_identities()) (void)dds::security_files(dir, id.name);
    return true;
  } catch (const std::runtime_error&) {
    return false;
  }
}

std::string make_security_folder(const fs::path& given, bool force) {
  const fs::path dir = fs::absolute(given);
  if (fs::exists(dir / "identity_ca.pem") && !force) {
    throw std::runtime_error("security: " + dir.string() +
                             " already has an identity CA; --force makes a new one (every host then needs the new "
                             "folder)");
  }
  fs::create_directories(dir / "ca");
  fs::permissions(dir, fs::perms::owner_all);
  fs::permissions(dir / "ca", fs::perms::owner_all);
  std::ostringstream made;
  make_ca(dir, "identity_ca", "/CN=hil identity CA");
  make_ca(dir, "permissions_ca", "/CN=hil permissions CA");
  made << "  identity CA     " << (dir / "identity_ca.pem").string() << "\n"
       << "  permissions CA  " << (dir / "permissions_ca.pem").string() << "\n";
  write_text(dir / "governance.xml", dds::governance_xml());
  sign(dir, dir / "governance.xml", dir / "governance.p7s");
  made << "  governance      " << (dir / "governance.p7s").string() << "\n";
  int serial = 1;
  for (const auto& id : dds::security_identities()) {
    const fs::path own = dir / id.name;
    fs::create_directories(own);
    fs::permissions(own, fs::perms::owner_all);
    const fs::path request = own / "cert.csr";
    openssl(dir, {"req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-sha256",
                  "-subj", std::string("/").append(dds::security_subject(id.name)), "-keyout", (own / "key.pem").string(), "-out",
                  request.string()});
    openssl(dir, {"x509", "-req", "-sha256", "-days", kDays, "-in", request.string(), "-CA",
                  (dir / "identity_ca.pem").string(), "-CAkey", (dir / "ca" / "identity_ca_key.pem").string(),
                  "-set_serial", std::to_string(serial++), "-out", (own / "cert.pem").string()});
    fs::remove(request);
    write_text(own / "permissions.xml", dds::permissions_xml(id));
    sign(dir, own / "permissions.xml", own / "permissions.p7s");
    std::string publishes;
    for (const auto& t : id.publish) publishes += (publishes.empty() ? "" : ", ") + t;
    made << "  " << id.name << std::string(id.name.size() < 15 ? 16 - id.name.size() : 1, ' ') << own.string()
         << " (publishes " << publishes << ")\n";
  }
  return made.str();
}

namespace {
// A folder made by an earlier version holds that version's grants (the planner read joint states
// before it followed the plant's status): each identity's permissions are written and signed
// again, with the folder's own permissions CA, where they differ from this version's.
std::string renew_outdated_permissions(const fs::path& dir) {
  std::string renewed;
  if (!fs::exists(dir / "ca" / "permissions_ca_key.pem")) return renewed;  // a host given the folder without the CA key
  for (const auto& id : dds::security_identities()) {
    const fs::path own = dir / id.name;
    std::ifstream in(own / "permissions.xml");
    std::stringstream text;
    text << in.rdbuf();
    const std::string current = dds::permissions_xml(id);
    if (text.str() == current) continue;
    write_text(own / "permissions.xml", current);
    sign(dir, own / "permissions.xml", own / "permissions.p7s");
    renewed += "security: " + id.name + "'s permissions in " + dir.string() + " were an earlier version's: signed again\n";
  }
  return renewed;
}
}  // namespace

std::string ensure_security_folder(const fs::path& dir) {
  if (security_folder_complete(dir)) return renew_outdated_permissions(dir);
  if (fs::exists(dir / "identity_ca.pem")) {
    // A partial folder is someone's: name what it lacks rather than replace its CA.
    for (const auto& id : dds::security_identities()) (void)dds::security_files(dir, id.name);
  }
  (void)make_security_folder(dir);
  return {};
}

}  // namespace hil::supervisor
