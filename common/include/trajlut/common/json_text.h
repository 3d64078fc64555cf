#pragma once
// JSON text shared by every writer of it (the CLI's export/query/status, a
// solved cell's JSON, the benchmark tools): numbers that round-trip, string
// literals, arrays.
#include <string>
#include <vector>

namespace trajlut {

// %.17g: every double prints so that parsing it back gives the same bits.
std::string number_text(double v);
// A JSON string literal, quotes included; control characters escaped.
std::string json_string(const std::string& s);
// '[1.5,2,-0.001]' with number_text().
std::string json_array(const std::vector<double>& values);

}  // namespace trajlut
