#pragma once
// Text output helpers shared by export/query/status: CSV fields here; numbers that
// round-trip, JSON strings and arrays from trajlut/common/json_text.h (trajlut::number_text,
// json_string, json_array).
#include <string>

#include "trajlut/common/json_text.h"

namespace trajlut::cli {

// A CSV field (RFC 4180): quoted when it holds a comma, quote or line break.
std::string csv_field(const std::string& s);

}  // namespace trajlut::cli
