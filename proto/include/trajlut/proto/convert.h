#pragma once
// trajlut::CellResult / Seed <-> their wire messages, and the size checks a
// receiver applies before storing a result it got from the network.
#include <string>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/common/scenario.h"
#include "trajlut/proto/messages.pb.h"

namespace trajlut::proto {

void to_proto(const trajlut::CellResult& in, CellResult* out);
trajlut::CellResult from_proto(const CellResult& in);
void to_proto(const trajlut::Seed& in, Seed* out);
trajlut::Seed from_proto(const Seed& in);

void to_proto(const trajlut::ScenarioSource& in, ScenarioSource* out);
// path <- name (used in the parser's error messages).
trajlut::ScenarioSource from_proto(const ScenarioSource& in);

// "" when the array sizes agree with n_joints / n_ctrl / n_via and every number
// is finite; otherwise a reason naming the field.
std::string validate(const CellResult& result);

const char* status_name(CellStatus status);  // "converged", "feasible", "infeasible", "failed"

}  // namespace trajlut::proto
