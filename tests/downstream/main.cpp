// trajlut_downstream TABLE: opens a one-cell table written by the installed
// `trajlut run` through the installed lookup library and checks what it
// returns.  Exit 0 when every check holds, 1 otherwise.
#include <cmath>
#include <cstddef>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "trajlut/store/lookup_table.h"

namespace {

int g_failures = 0;

void check(bool ok, const std::string& what) {
  if (!ok) {
    std::cerr << "trajlut_downstream: failed: " << what << '\n';
    ++g_failures;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: trajlut_downstream TABLE\n";
    return 2;
  }
  try {
    const trajlut::lookup::LookupTable table = trajlut::lookup::LookupTable::open(argv[1]);
    check(table.n_stored() == 1, "one stored cell, got " + std::to_string(table.n_stored()));
    check(!table.job().axes.empty(), "the job has axes");

    // The stored cell's own parameters: it is its own nearest cell, at distance 0.
    const std::vector<double> params = table.cell(0).params;
    check(params.size() == table.job().axes.size(), "one parameter per axis");
    trajlut::lookup::NearestOptions any_status;
    any_status.converged_only = false;
    const trajlut::lookup::Match match = table.nearest(params, any_status);
    check(match.cell.cell_id == 0, "nearest cell is cell 0");
    check(std::abs(match.distance) <= 1e-12, "distance 0 (within 1e-12 grid steps)");
    check(match.cell.has_result, "the cell has a result");

    const trajlut::CellResult& r = match.cell.result;
    check(std::isfinite(r.T) && r.T > 0, "final time T > 0, got " + std::to_string(r.T));
    check(r.n_joints > 0 && r.n_ctrl > 0, "joints and control points");
    check(r.coefficients.size() == static_cast<std::size_t>(r.n_joints) * static_cast<std::size_t>(r.n_ctrl),
          "n_joints * n_ctrl coefficients");
    for (const double c : r.coefficients) check(std::isfinite(c), "finite coefficient");

    // A query with one value too few is rejected as bad input.
    bool rejected = false;
    try {
      table.nearest(std::vector<double>(params.size() - 1, 0.0), any_status);
    } catch (const trajlut::lookup::LookupError& e) {
      rejected = e.kind() == trajlut::lookup::ErrorKind::kBadInput;
    }
    check(rejected, "a query with too few values throws LookupError kBadInput");

    std::cout << "trajlut_downstream: job " << table.job().name << ", cell 0 "
              << trajlut::lookup::status_name(r.status) << ", T " << r.T << " s, " << r.n_joints
              << " joints\n";
  } catch (const std::exception& e) {
    std::cerr << "trajlut_downstream: error: " << e.what() << '\n';
    return 1;
  }
  return g_failures == 0 ? 0 : 1;
}
