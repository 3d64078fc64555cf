#pragma once
// LookupError kinds -> the documented exit codes (exit_codes.h).
#include "exit_codes.h"
#include "trajlut/store/lookup_table.h"

namespace trajlut::cli {

inline Exit exit_for(lookup::ErrorKind kind) {
  switch (kind) {
    case lookup::ErrorKind::kNotFound: return Exit::kNotFound;
    case lookup::ErrorKind::kBadDatabase: return Exit::kBadDatabase;
    case lookup::ErrorKind::kBadInput: return Exit::kUsage;
  }
  return Exit::kRuntime;
}

}  // namespace trajlut::cli
