#pragma once
// Text output helpers shared by export/query/status: numbers that round-trip, JSON strings
// and arrays, CSV fields.
#include <string>
#include <vector>

namespace trajlut::cli {

// %.17g: every double prints so that parsing it back gives the same bits.
std::string number_text(double v);
// A JSON string literal, quotes included; control characters escaped.
std::string json_string(const std::string& s);
// '[1.5,2,-0.001]' with number_text().
std::string json_array(const std::vector<double>& values);
// A CSV field (RFC 4180): quoted when it holds a comma, quote or line break.
std::string csv_field(const std::string& s);

}  // namespace trajlut::cli
