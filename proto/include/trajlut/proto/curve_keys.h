#pragma once
// CURVE key files.  A key file holds one 40-character Z85 key (ZeroMQ's text
// form of a 32-byte key) on a line; blank lines and lines starting with '#' are
// ignored.  An allow-list file holds one Z85 public key per line, same rules.
#include <string>
#include <vector>

namespace trajlut::proto {

struct CurveKeyPair {
  std::string public_z85;
  std::string secret_z85;
};

CurveKeyPair generate_curve_keypair();
// Public key of a Z85 secret key.
std::string curve_public_from_secret(const std::string& secret_z85);
// Writes "<prefix>.key" (secret, mode 0600) and "<prefix>.pub".
void write_curve_keypair(const CurveKeyPair& keys, const std::string& prefix);
// Throws std::runtime_error naming the file when missing, empty or not a Z85 key.
std::string read_curve_key_file(const std::string& path);
std::vector<std::string> read_curve_allow_list(const std::string& path);

}  // namespace trajlut::proto
