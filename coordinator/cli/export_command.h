#pragma once
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "trajlut/common/json.h"
#include "trajlut/store/lookup_table.h"

namespace trajlut::cli {

// `trajlut export --db FILE --format csv|json [--out FILE] [--job ID]`.
void add_export_command(CLI::App& app);

// One exported value: the same names and values in CSV and JSON.
struct ExportField {
  std::string name;
  Json value;  // number, string, array of numbers, or null
};

// A field's CSV text (before quoting): a string as it is, null as "", numbers and
// arrays as their JSON text.
std::string csv_text(const ExportField& field);
// The fields as one JSON object, in their order.
Json fields_object(const std::vector<ExportField>& fields);

// The fields of one cell in export order: job_id, cell_id, one column per axis (named by
// the axis), state, attempts, losses, then the result columns (null without a result).
std::vector<ExportField> export_fields(const lookup::JobInfo& job, const lookup::StoredCell& cell);

}  // namespace trajlut::cli
