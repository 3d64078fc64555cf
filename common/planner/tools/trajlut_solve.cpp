// trajlut-solve: the `trajlut solve` subcommand as a standalone program, for
// debugging the planner without the rest of the CLI.  Same options and exit
// codes as `trajlut solve`.
#include <CLI/CLI.hpp>

#include <iostream>

#include "exit_codes.h"
#include "solve_command.h"
#include "trajlut/common/scenario.h"

int main(int argc, char** argv) {
  using trajlut::cli::Exit;
  CLI::App app{"trajlut-solve: solve one table cell (the `trajlut solve` subcommand)"};
  app.require_subcommand(1, 1);
  add_solve_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : static_cast<int>(Exit::kUsage);
  } catch (const trajlut::cli::CliError& e) {
    std::cerr << "trajlut-solve: error: " << e.what() << '\n';
    return static_cast<int>(e.code());
  } catch (const trajlut::ScenarioError& e) {
    std::cerr << "trajlut-solve: error: " << e.what() << '\n';
    return static_cast<int>(Exit::kUsage);
  } catch (const std::exception& e) {
    std::cerr << "trajlut-solve: error: " << e.what() << '\n';
    return static_cast<int>(Exit::kRuntime);
  }
  return 0;
}
