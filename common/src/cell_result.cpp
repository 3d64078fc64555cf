#include "trajlut/common/cell_result.h"

namespace trajlut {

const char* to_string(CellStatus s) {
  switch (s) {
    case CellStatus::kConverged: return "converged";
    case CellStatus::kInfeasible: return "infeasible";
    case CellStatus::kFailed: return "failed";
    case CellStatus::kFeasible: return "feasible";
  }
  return "unknown";  // an out-of-range value read from a peer: named, not UB
}

}  // namespace trajlut
