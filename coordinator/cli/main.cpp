// trajlut: the command line tool.  One binary, one subcommand per use case (docs/cli.md):
//   run (embedded farm), submit/status/cancel (cluster), export, query (online phase),
//   solve (one cell, for debugging), keygen (CURVE keys for deploy/), check-table (consistency of a
//   table), fit (collision meshes).
#include <CLI/CLI.hpp>

#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "check_table_command.h"
#include "control_commands.h"
#include "exit_codes.h"
#include "export_command.h"
#include "fit_command.h"
#include "keygen_command.h"
#include "lookup_errors.h"
#include "query_command.h"
#include "run_command.h"
#include "solve_command.h"
#include "trajlut/common/cell_result.h"
#include "trajlut/common/scenario.h"

namespace {

const char* const kSubcommands[] = {"run", "submit", "status", "cancel", "export",
                                    "query", "solve", "keygen", "check-table", "fit"};

// CLI11 reports an unknown subcommand as "arguments were not expected"; say what it is.
bool is_unknown_subcommand(int argc, char** argv, std::string* name) {
  if (argc < 2 || argv[1][0] == '-') return false;
  for (const char* known : kSubcommands) {
    if (std::strcmp(argv[1], known) == 0) return false;
  }
  *name = argv[1];
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using trajlut::cli::Exit;
  CLI::App app{
      "trajlut: lookup tables of optimal reference trajectories, computed on GPU farms "
      "and served back to warm-start an online planner."};
  app.name("trajlut");
  app.set_version_flag("--version", std::string("trajlut ") + TRAJLUT_VERSION + " (planner version " +
                                        std::to_string(trajlut::kPlannerVersion) + ")");
  app.require_subcommand(1, 1);
  app.footer(std::string("Examples:\n"
                         "  trajlut run examples/capture.yaml --db capture.sqlite\n"
                         "  trajlut submit job.yaml --endpoint tcp://head:5555\n"
                         "  trajlut status --watch\n"
                         "  trajlut export --db capture.sqlite --format csv --out capture.csv\n"
                         "  trajlut query --db catch.sqlite -p y=0.05 -p vx=-0.6 -p vz=4.7 --reoptimize\n"
                         "  trajlut solve examples/catch.yaml --param y=0.05 --param vx=-0.6 --param vz=4.7\n"
                         "  trajlut check-table --db catch.sqlite --sample 20\n"
                         "  trajlut fit robots/arm.urdf --out arm-fit.json\n"
                         "Run `trajlut SUBCOMMAND --help` for each subcommand's options.\n\n") +
             trajlut::cli::exit_codes_help());

  trajlut::cli::add_run_command(app);
  trajlut::cli::add_control_commands(app);
  trajlut::cli::add_export_command(app);
  trajlut::cli::add_query_command(app);
  trajlut::cli::add_keygen_command(app);
  trajlut::cli::add_check_table_command(app);
  trajlut::cli::add_fit_command(app);
  add_solve_command(app);

  std::string unknown;
  if (is_unknown_subcommand(argc, argv, &unknown)) {
    std::cerr << "trajlut: error: unknown subcommand '" << unknown << "' (expected one of:";
    for (const char* known : kSubcommands) std::cerr << ' ' << known;
    std::cerr << "; see trajlut --help)\n";
    return static_cast<int>(Exit::kUsage);
  }

  // The subcommands run from their CLI11 callbacks, i.e. inside parse().
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int cli11_code = app.exit(e);  // prints help/version, or the parse error
    return cli11_code == 0 ? 0 : static_cast<int>(Exit::kUsage);
  } catch (const trajlut::cli::CliError& e) {
    std::cerr << "trajlut: error: " << e.what() << '\n';
    return static_cast<int>(e.code());
  } catch (const trajlut::lookup::LookupError& e) {
    std::cerr << "trajlut: error: " << e.what() << '\n';
    return static_cast<int>(trajlut::cli::exit_for(e.kind()));
  } catch (const trajlut::ScenarioError& e) {
    std::cerr << "trajlut: error: " << e.what() << '\n';
    return static_cast<int>(Exit::kUsage);
  } catch (const std::invalid_argument& e) {
    std::cerr << "trajlut: error: " << e.what() << '\n';
    return static_cast<int>(Exit::kUsage);
  } catch (const std::exception& e) {
    std::cerr << "trajlut: error: " << e.what() << '\n';
    return static_cast<int>(Exit::kRuntime);
  }
  return static_cast<int>(Exit::kOk);
}
