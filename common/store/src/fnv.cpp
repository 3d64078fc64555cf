#include "trajlut/store/fnv.h"

#include <cstdio>

namespace trajlut::store {

void Fnv1a64::feed(const unsigned char* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    h_ ^= p[i];
    h_ *= 1099511628211ull;
  }
}

Fnv1a64& Fnv1a64::field(const std::string& bytes) {
  std::uint64_t n = bytes.size();
  unsigned char len[8];
  for (unsigned char& b : len) {
    b = static_cast<unsigned char>(n & 0xff);
    n >>= 8;
  }
  feed(len, sizeof len);
  feed(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  return *this;
}

std::string Fnv1a64::hex() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
  return buf;
}

}  // namespace trajlut::store
