#include "trajlut/proto/curve_keys.h"

#include <sys/stat.h>
#include <zmq.h>

#include <array>
#include <fstream>
#include <stdexcept>

namespace trajlut::proto {

namespace {

constexpr std::size_t kZ85KeyLength = 40;  // 32 bytes in Z85

bool is_z85_key(const std::string& s) {
  if (s.size() != kZ85KeyLength) return false;
  std::array<std::uint8_t, 32> bytes{};
  return zmq_z85_decode(bytes.data(), s.c_str()) != nullptr;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> read_key_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read CURVE key file '" + path + "'");
  std::vector<std::string> keys;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (!is_z85_key(t)) {
      throw std::runtime_error("CURVE key file '" + path + "' line " + std::to_string(line_no) +
                               ": not a 40-character Z85 key");
    }
    keys.push_back(t);
  }
  return keys;
}

}  // namespace

CurveKeyPair generate_curve_keypair() {
  std::array<char, kZ85KeyLength + 1> pub{};
  std::array<char, kZ85KeyLength + 1> sec{};
  if (zmq_curve_keypair(pub.data(), sec.data()) != 0) {
    throw std::runtime_error("zmq_curve_keypair failed: libzmq built without CURVE support?");
  }
  return {pub.data(), sec.data()};
}

std::string curve_public_from_secret(const std::string& secret_z85) {
  std::array<char, kZ85KeyLength + 1> pub{};
  if (!is_z85_key(secret_z85) || zmq_curve_public(pub.data(), secret_z85.c_str()) != 0) {
    throw std::runtime_error("not a valid Z85 CURVE secret key");
  }
  return pub.data();
}

void write_curve_keypair(const CurveKeyPair& keys, const std::string& prefix) {
  const std::string secret_path = prefix + ".key";
  const std::string public_path = prefix + ".pub";
  {
    std::ofstream out(secret_path, std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + secret_path + "'");
    out << "# trajlut CURVE secret key (Z85); keep private\n" << keys.secret_z85 << "\n";
  }
  chmod(secret_path.c_str(), S_IRUSR | S_IWUSR);
  std::ofstream out(public_path, std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write '" + public_path + "'");
  out << "# trajlut CURVE public key (Z85)\n" << keys.public_z85 << "\n";
}

std::string read_curve_key_file(const std::string& path) {
  const std::vector<std::string> keys = read_key_lines(path);
  if (keys.size() != 1) {
    throw std::runtime_error("CURVE key file '" + path + "' must hold exactly one key, found " +
                             std::to_string(keys.size()));
  }
  return keys[0];
}

std::vector<std::string> read_curve_allow_list(const std::string& path) {
  std::vector<std::string> keys = read_key_lines(path);
  if (keys.empty()) throw std::runtime_error("CURVE allow-list '" + path + "' holds no keys");
  return keys;
}

}  // namespace trajlut::proto
