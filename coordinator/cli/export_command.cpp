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
#include "job_id.h"
#include "text_format.h"
#include "trajlut/store/schema.h"

namespace trajlut::cli {
namespace {

struct ExportOptions {
  std::string db;
  std::string format;
  std::string out;
  std::uint64_t job_id = 0;
  bool force = false;
};

constexpr char kSqliteMagic[] = "SQLite format 3";  // the first 16 bytes, NUL included

bool is_sqlite_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  char head[sizeof kSqliteMagic] = {};
  return in.read(head, sizeof head) && std::memcmp(head, kSqliteMagic, sizeof head) == 0;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// An export creates its output; it never replaces a database.  Refused: the database being
// exported (under any name), any SQLite file, the journal/WAL/shm file of one, and, without
// --force, any other existing file.
void check_output(const ExportOptions& options) {
  namespace fs = std::filesystem;
  const fs::path target(options.out);
  std::error_code ec;
  if (target == fs::path(options.db) || fs::equivalent(target, options.db, ec)) {
    throw CliError(Exit::kUsage, "--out " + options.out + " is the database being exported");
  }
  for (const char* sidecar : {"-journal", "-wal", "-shm"}) {
    if (!ends_with(options.out, sidecar)) continue;
    const fs::path base = options.out.substr(0, options.out.size() - std::strlen(sidecar));
    if (is_sqlite_file(base)) {
      throw CliError(Exit::kUsage, "--out " + options.out + " belongs to the SQLite database " +
                                       base.string() + "; export never replaces a database's files");
    }
  }
  const fs::file_status st = fs::status(target, ec);
  if (ec || !fs::exists(st)) return;
  if (fs::is_directory(st)) {
    throw CliError(Exit::kUsage, "--out " + options.out + " is a directory");
  }
  if (is_sqlite_file(target)) {
    throw CliError(Exit::kUsage, "--out " + options.out +
                                     " is an SQLite database; export never replaces one");
  }
  if (!options.force) {
    throw CliError(Exit::kUsage,
                   "--out " + options.out + " exists; pass --force to replace it");
  }
}

ExportField field(const std::string& name, Json value) { return {name, std::move(value)}; }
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
      out << (i ? "," : "") << csv_field(csv_text(fields[i]));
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

void write_json(const lookup::LookupTable& table, std::ostream& out) {
  const lookup::JobInfo& job = table.job();
  Json head;
  head["job_id"] = job.job_id;
  head["name"] = job.name;
  head["state"] = job.state;
  head["scenario_name"] = job.scenario_name;
  head["n_cells"] = job.n_cells;
  head["created_at"] = job.created_at;
  head["finished_at"] = job.finished_at ? Json(*job.finished_at) : Json();
  Json& axes = head["axes"] = Json::array();
  for (const lookup::Axis& a : job.axes) {
    Json axis;
    axis["name"] = a.name;
    axis["min"] = a.min;
    axis["max"] = a.max;
    axis["points"] = a.points;
    axes.push_back(std::move(axis));
  }
  // One cell per line, written as it is read: a table's export never has to fit in memory.
  out << "{\"format\":\"trajlut-export\",\"schema_version\":" << store::kSchemaVersion
      << ",\n \"job\":" << head.dump() << ",\n \"cells\":[";
  bool first = true;
  table.for_each_cell([&](const lookup::StoredCell& cell) {
    out << (first ? "\n  " : ",\n  ") << fields_object(export_fields(job, cell)).dump();
    first = false;
  });
  out << "\n ]}\n";
}

void run_export(const ExportOptions& options) {
  const bool to_file = !options.out.empty() && options.out != "-";
  if (to_file) check_output(options);
  const lookup::LookupTable table = lookup::LookupTable::open(options.db, options.job_id);
  const auto write = [&](std::ostream& out) {
    if (options.format == "csv") {
      write_csv(table, out);
    } else {
      write_json(table, out);
    }
  };
  if (!to_file) {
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

std::string csv_text(const ExportField& f) {
  if (f.value.is_string()) return f.value.get<std::string>();
  if (f.value.is_null()) return "";
  return f.value.dump();
}

Json fields_object(const std::vector<ExportField>& fields) {
  Json o = Json::object();
  for (const ExportField& f : fields) o[f.name] = f.value;
  return o;
}

std::vector<ExportField> export_fields(const lookup::JobInfo& job, const lookup::StoredCell& cell) {
  std::vector<ExportField> f;
  f.push_back(field("job_id", job.job_id));
  f.push_back(field("cell_id", cell.cell_id));
  for (std::size_t k = 0; k < job.axes.size(); ++k) {
    f.push_back(field(job.axes[k].name, cell.params.at(k)));
  }
  f.push_back(field("state", cell.state));
  f.push_back(field("attempts", cell.attempts));
  f.push_back(field("losses", cell.losses));
  const std::size_t first_result_field = f.size();
  const CellResult& r = cell.result;
  f.push_back(field("status", lookup::status_name(r.status)));
  f.push_back(field("reason", r.reason));
  f.push_back(field("cost", r.cost));
  f.push_back(field("max_violation", r.max_violation));
  f.push_back(field("T", r.T));
  f.push_back(field("min_signed_distance", r.min_signed_distance));
  f.push_back(field("iterations", r.iterations));
  f.push_back(field("evaluations", r.evaluations));
  f.push_back(field("starts", r.starts));
  f.push_back(field("best_start", r.best_start));
  f.push_back(field("wall_s", r.time.wall_s));
  f.push_back(field("collision_s", r.time.collision_s));
  f.push_back(field("gpu_wait_s", r.time.gpu_wait_s));
  f.push_back(field("dynamics_s", r.time.dynamics_s));
  f.push_back(field("solver_s", r.time.solver_s));
  f.push_back(field("worker", cell.worker));
  f.push_back(field("backend", cell.backend));
  f.push_back(field("gpu_name", cell.gpu_name));
  f.push_back(field("attempt", cell.attempt));
  f.push_back(field("n_seeds", cell.n_seeds));
  f.push_back(field("stored_at", cell.stored_at));
  f.push_back(field("n_joints", r.n_joints));
  f.push_back(field("n_ctrl", r.n_ctrl));
  f.push_back(field("n_via", r.n_via));
  f.push_back(field("coefficients", r.coefficients));
  f.push_back(field("t_via", r.t_via));
  f.push_back(field("q_via", r.q_via));
  f.push_back(field("base_pose_via", r.base_pose_via));
  if (!cell.has_result) {
    // Pending and leased cells: the result columns exist but are empty (NULL in SQLite).
    for (std::size_t i = first_result_field; i < f.size(); ++i) {
      f[i].value = nullptr;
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
  sub->add_option("--out,-o", options->out, "Output file (default: stdout); written atomically, never over an existing file\n"
                  "without --force");
  sub->add_flag("--force", options->force,
                 "Replace an existing --out file (never a database or any SQLite file)");
  sub->add_option("--job", options->job_id, "Job id (needed when the file holds several jobs)")
      ->check(job_id_check());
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
