#pragma once
// Text output helpers shared by export/query/status: CSV fields here; JSON and the
// number policy from trajlut/common/json.h (trajlut::Json, number_text, json_array).
#include <string>

#include "trajlut/common/json.h"

namespace trajlut::cli {

// A CSV field (RFC 4180): quoted when it holds a comma, quote or line break.
std::string csv_field(const std::string& s);

// Text from a table or a peer (job names) as it may reach a terminal: control characters
// (C0, DEL) written as \xNN, so a name cannot move the cursor or rewrite the screen.
std::string printable(const std::string& s);

}  // namespace trajlut::cli
