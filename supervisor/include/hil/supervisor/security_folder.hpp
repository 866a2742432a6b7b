#pragma once
// Makes a DDS Security folder (dds/include/hil/dds/security.hpp has its layout) with Debian's
// openssl: an identity CA and a permissions CA (ECDSA P-256), one certificate and key per
// identity, the governance and each identity's permissions signed by the permissions CA as
// S/MIME. The unsigned documents stay beside the signed ones, for reading.

#include <filesystem>
#include <string>

namespace hil::supervisor {

// True when `dir` holds a complete folder (every identity's files).
[[nodiscard]] bool security_folder_complete(const std::filesystem::path& dir);

// Makes the folder; refuses (std::runtime_error) a folder that already has a CA unless `force`.
// Returns one line per file made, for the terminal.
std::string make_security_folder(const std::filesystem::path& dir, bool force = false);

// The folder of a secured run: made when absent; throws, naming what is missing, when partial.
// Permissions an earlier version wrote are signed again as this version grants them (where the
// folder holds its permissions CA's key); returns a line for each, for the terminal.
std::string ensure_security_folder(const std::filesystem::path& dir);

}  // namespace hil::supervisor
