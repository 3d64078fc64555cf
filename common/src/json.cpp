#include "trajlut/common/json.h"

#include <cmath>
#include <stdexcept>

namespace trajlut {

std::string number_text(double v) { return Json(v).dump(); }

std::string json_string(const std::string& s) { return Json(s).dump(); }

std::string json_array(const double* values, std::size_t n) {
  return Json(std::vector<double>(values, values + n)).dump();
}

std::string json_array(const std::vector<double>& values) { return Json(values).dump(); }

std::vector<double> parse_json_numbers(const std::string& text) {
  Json doc;
  try {
    doc = Json::parse(text);
  } catch (const Json::exception& e) {
    throw std::invalid_argument(std::string("not a JSON array of numbers: ") + e.what());
  }
  if (!doc.is_array()) throw std::invalid_argument("not a JSON array");
  std::vector<double> values;
  values.reserve(doc.size());
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const Json& element = doc[i];
    if (!element.is_number() || !std::isfinite(element.get<double>())) {
      throw std::invalid_argument("element " + std::to_string(i) + " is not a finite number");
    }
    values.push_back(element.get<double>());
  }
  return values;
}

}  // namespace trajlut
