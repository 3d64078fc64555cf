#include "export_command.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <ostream>

#include "exit_codes.h"
#include "text_format.h"
#include "trajlut/coordinator/store_schema.h"

namespace trajlut::cli {
namespace {

struct ExportOptions {
  std::string db;
  std::string format;
  std::string out;
  std::uint64_t job_id = 0;
};

using Kind = ExportField::Kind;

ExportField number(const std::string& name, double v) { return {name, Kind::kNumber, number_text(v)}; }
ExportField integer(const std::string& name, long long v) {
  return {name, Kind::kNumber, std::to_string(v)};
}
ExportField string(const std::string& name, const std::string& v) { return {name, Kind::kString, v}; }
ExportField array(const std::string& name, const std::vector<double>& v) {
  return {name, Kind::kArray, json_array(v)};
}

void write_csv(const lookup::LookupTable& table, std::ostream& out) {
  bool header = false;
  table.for_each_cell([&](const lookup::StoredCell& cell) {
    const std::vector<ExportField> fields = export_fields(table.job(), cell);
    if (!header) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        out << (i ? "," : "") << csv_field(fields[i].name);
      }
      out << '\n';
      header = true;
    }
    for (std::size_t i = 0; i < fields.size(); ++i) {
      out << (i ? "," : "") << csv_field(fields[i].text);
    }
    out << '\n';
  });
  if (!header) {
    // A job without cells still gets its header, so readers see the columns.
    lookup::StoredCell none;
    none.params.resize(table.job().axes.size());
    const std::vector<ExportField> fields = export_fields(table.job(), none);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      out << (i ? "," : "") << csv_field(fields[i].name);
    }
    out << '\n';
  }
}

std::string json_value(const ExportField& f) {
  switch (f.kind) {
    case Kind::kNumber:
    case Kind::kArray: return f.text;
    case Kind::kString: return json_string(f.text);
    case Kind::kNull: break;
  }
  return "null";
}

void write_json(const lookup::LookupTable& table, std::ostream& out) {
  const lookup::JobInfo& job = table.job();
  out << "{\"format\":\"trajlut-export\",\"schema_version\":" << coordinator::kSchemaVersion
      << ",\n \"job\":{\"job_id\":" << job.job_id << ",\"name\":" << json_string(job.name)
      << ",\"state\":" << json_string(job.state)
      << ",\"scenario_name\":" << json_string(job.scenario_name) << ",\"n_cells\":" << job.n_cells
      << ",\"created_at\":" << number_text(job.created_at) << ",\"finished_at\":"
      << (job.finished_at ? number_text(*job.finished_at) : "null") << ",\"axes\":[";
  for (std::size_t k = 0; k < job.axes.size(); ++k) {
    const lookup::Axis& a = job.axes[k];
    out << (k ? "," : "") << "{\"name\":" << json_string(a.name) << ",\"min\":" << number_text(a.min)
        << ",\"max\":" << number_text(a.max) << ",\"points\":" << a.points << "}";
  }
  out << "]},\n \"cells\":[";
  bool first = true;
  table.for_each_cell([&](const lookup::StoredCell& cell) {
    out << (first ? "\n  {" : ",\n  {");
    first = false;
    const std::vector<ExportField> fields = export_fields(job, cell);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      out << (i ? "," : "") << json_string(fields[i].name) << ":" << json_value(fields[i]);
    }
    out << "}";
  });
  out << "\n ]}\n";
}

void run_export(const ExportOptions& options) {
  const lookup::LookupTable table = lookup::LookupTable::open(options.db, options.job_id);
  const auto write = [&](std::ostream& out) {
    if (options.format == "csv") {
      write_csv(table, out);
    } else {
      write_json(table, out);
    }
  };
  if (options.out.empty() || options.out == "-") {
    write(std::cout);
    std::cout.flush();
    if (!std::cout) throw CliError(Exit::kRuntime, "writing to stdout failed");
    return;
  }
  // Write beside the target and rename: a failed export never leaves a half-written file,
  // and never touches the database (opened read-only).
  const std::filesystem::path target(options.out);
  const std::filesystem::path tmp = target.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) {
      throw CliError(Exit::kRuntime, "cannot write " + tmp.string() + ": " + std::strerror(errno));
    }
    try {
      write(out);
    } catch (...) {
      out.close();
      std::filesystem::remove(tmp);
      throw;
    }
    out.close();
    if (!out) {
      std::filesystem::remove(tmp);
      throw CliError(Exit::kRuntime, "writing " + tmp.string() + " failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw CliError(Exit::kRuntime, "cannot rename to " + target.string() + ": " + ec.message());
  }
  std::cerr << "exported job " << table.job().job_id << " (" << table.job().n_cells
            << " cells) to " << target.string() << '\n';
}

}  // namespace

std::vector<ExportField> export_fields(const lookup::JobInfo& job, const lookup::StoredCell& cell) {
  std::vector<ExportField> f;
  f.push_back(integer("job_id", static_cast<long long>(job.job_id)));
  f.push_back(integer("cell_id", static_cast<long long>(cell.cell_id)));
  for (std::size_t k = 0; k < job.axes.size(); ++k) {
    f.push_back(number(job.axes[k].name, cell.params.at(k)));
  }
  f.push_back(string("state", cell.state));
  f.push_back(integer("attempts", cell.attempts));
  f.push_back(integer("losses", cell.losses));
  const std::size_t first_result_field = f.size();
  const CellResult& r = cell.result;
  f.push_back(string("status", lookup::status_name(r.status)));
  f.push_back(string("reason", r.reason));
  f.push_back(number("cost", r.cost));
  f.push_back(number("max_violation", r.max_violation));
  f.push_back(number("T", r.T));
  f.push_back(number("min_signed_distance", r.min_signed_distance));
  f.push_back(integer("iterations", r.iterations));
  f.push_back(integer("evaluations", r.evaluations));
  f.push_back(integer("starts", r.starts));
  f.push_back(integer("best_start", r.best_start));
  f.push_back(number("wall_s", r.time.wall_s));
  f.push_back(number("collision_s", r.time.collision_s));
  f.push_back(number("gpu_wait_s", r.time.gpu_wait_s));
  f.push_back(number("dynamics_s", r.time.dynamics_s));
  f.push_back(number("solver_s", r.time.solver_s));
  f.push_back(string("worker", cell.worker));
  f.push_back(string("backend", cell.backend));
  f.push_back(string("gpu_name", cell.gpu_name));
  f.push_back(integer("attempt", cell.attempt));
  f.push_back(integer("n_seeds", cell.n_seeds));
  f.push_back(number("stored_at", cell.stored_at));
  f.push_back(integer("n_joints", r.n_joints));
  f.push_back(integer("n_ctrl", r.n_ctrl));
  f.push_back(integer("n_via", r.n_via));
  f.push_back(array("coefficients", r.coefficients));
  f.push_back(array("t_via", r.t_via));
  f.push_back(array("q_via", r.q_via));
  f.push_back(array("base_pose_via", r.base_pose_via));
  if (!cell.has_result) {
    // Pending and leased cells: the result columns exist but are empty (NULL in SQLite).
    for (std::size_t i = first_result_field; i < f.size(); ++i) {
      f[i].kind = Kind::kNull;
      f[i].text.clear();
    }
  }
  return f;
}

void add_export_command(CLI::App& app) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand("export", "Write a table (one row per cell) as CSV or JSON");
  sub->add_option("--db", options->db, "The table's SQLite file (opened read-only)")->required();
  sub->add_option("--format", options->format, "csv or json")
      ->required()
      ->check(CLI::IsMember({"csv", "json"}));
  sub->add_option("--out,-o", options->out, "Output file (default: stdout); written atomically");
  sub->add_option("--job", options->job_id, "Job id (needed when the file holds several jobs)");
  sub->footer(
      "Columns: job_id, cell_id, one column per axis (named by the axis), state, attempts,\n"
      "losses, status, reason, cost, max_violation, T, min_signed_distance, iterations,\n"
      "evaluations, starts, best_start, the time split, worker, backend, gpu_name, attempt,\n"
      "n_seeds, stored_at, n_joints, n_ctrl, n_via, and the arrays coefficients, t_via,\n"
      "q_via, base_pose_via as JSON text.  Result columns are empty (JSON null) for cells\n"
      "without a result yet.  Numbers have 17 significant digits (exact round trip).\n\n"
      "Examples:\n"
      "  trajlut export --db capture.sqlite --format csv --out capture.csv\n"
      "  trajlut export --db capture.sqlite --format json | jq '.cells[0].cost'\n"
      "  trajlut export --db farm.sqlite --job 3 --format json --out job3.json\n");
  sub->callback([options] { run_export(*options); });
}

}  // namespace trajlut::cli
