#pragma once
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "trajlut/lookup/lookup_table.h"

namespace trajlut::cli {

// `trajlut export --db FILE --format csv|json [--out FILE] [--job ID]`.
void add_export_command(CLI::App& app);

// One exported value: the same names and texts in CSV and JSON.
struct ExportField {
  enum class Kind { kNumber, kString, kArray, kNull };
  std::string name;
  Kind kind = Kind::kNull;
  std::string text;  // number_text / raw string / json_array; "" for kNull
};

// The fields of one cell in export order: job_id, cell_id, one column per axis (named by
// the axis), state, attempts, losses, then the result columns (null without a result).
std::vector<ExportField> export_fields(const lookup::JobInfo& job, const lookup::StoredCell& cell);

}  // namespace trajlut::cli
