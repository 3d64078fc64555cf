#pragma once
// FNV-1a 64 over a sequence of byte fields: the hash behind jobs.spec_hash
// (trajlut/store/schema.h).
#include <cstddef>
#include <cstdint>
#include <string>

namespace trajlut::store {

class Fnv1a64 {
 public:
  // Each field is hashed as its 8-byte little-endian length, then its bytes, so a
  // field sequence has exactly one encoding: ("ab","c") != ("a","bc") whatever bytes
  // the fields hold (a separator byte alone is ambiguous once a field, e.g. a binary
  // mesh file, contains it).
  Fnv1a64& field(const std::string& bytes);
  std::uint64_t value() const { return h_; }
  // 16 lower-case hex digits.
  std::string hex() const;

 private:
  void feed(const unsigned char* p, std::size_t n);
  std::uint64_t h_ = 14695981039346656037ull;
};

}  // namespace trajlut::store
