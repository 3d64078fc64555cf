#pragma once
// JSON for every reader and writer of it (the store's array columns, the CLI's
// export/query, a solved cell's JSON, the benchmark tools), through nlohmann-json,
// with one number policy:
//  - a double is written as the shortest text that parses back to the same bits
//    (nlohmann-json's serializer: "0.1", "2.0", "1e-05", subnormals included);
//  - a non-finite double (NaN, +-inf) has no JSON form and is written as null;
//  - a reader of numbers accepts any JSON number that is a finite double
//    (subnormals and integers included) and rejects null, overflow ("1e999") and
//    anything that is not JSON ("nan", "inf", "0x10").
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace trajlut {

// Objects keep their keys in insertion order, as the writers list them.
using Json = nlohmann::ordered_json;

// One double as JSON text under the policy above ("null" when not finite).
std::string number_text(double v);
// A JSON string literal, quotes included.
std::string json_string(const std::string& s);
// '[1.5,2.0,-0.001]', each element as number_text() writes it.
std::string json_array(const double* values, std::size_t n);
std::string json_array(const std::vector<double>& values);

// A flat JSON array of finite numbers; throws std::invalid_argument naming the
// problem for anything else (including text after the array).
std::vector<double> parse_json_numbers(const std::string& text);

}  // namespace trajlut
