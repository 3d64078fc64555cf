#include "seed_policy.h"

#include <algorithm>
#include <map>
#include <utility>

#include "trajlut/proto/convert.h"

namespace trajlut::coordinator {

int SeedPolicy::add_seeds(Store& store, std::int64_t job_id, const Grid& grid, const std::vector<CellRow>& cells,
                          std::int64_t cell_id, proto::Cell* msg, std::vector<std::int64_t>* neighbours) const {
  if (max_seeds_ <= 0) return 0;
  const auto converged = [&](std::int64_t c) {
    return c >= 0 && cells[c].state == CellState::kDone && cells[c].status == proto::CELL_CONVERGED;
  };
  struct Candidate {
    std::int64_t near, far;  // far = -1: the neighbour itself
  };
  std::vector<Candidate> candidates;
  std::vector<std::int64_t> solved;
  for (const Grid::AxisRay& ray : grid.rays(cell_id)) {
    if (!converged(ray.near)) continue;
    solved.push_back(ray.near);
    if (extrapolated_ && converged(ray.far)) {
      solved.push_back(ray.far);
      candidates.push_back({ray.near, ray.far});
    }
    candidates.push_back({ray.near, -1});
  }
  if (candidates.empty()) return 0;
  std::sort(solved.begin(), solved.end());
  solved.erase(std::unique(solved.begin(), solved.end()), solved.end());
  std::map<std::int64_t, trajlut::Seed> splines;
  for (auto& [c, seed] : store.converged_splines(job_id, solved)) splines.emplace(c, std::move(seed));
  int n = 0;
  for (const Candidate& cand : candidates) {
    if (n == max_seeds_) break;
    const auto near = splines.find(cand.near);
    if (near == splines.end()) continue;
    if (cand.far < 0) {
      proto::to_proto(near->second, msg->add_seeds());
      if (neighbours) neighbours->push_back(cand.near);
      ++n;
      continue;
    }
    const auto far = splines.find(cand.far);
    if (far == splines.end() || far->second.coefficients.size() != near->second.coefficients.size()) continue;
    trajlut::Seed ex;
    ex.T = 2.0 * near->second.T - far->second.T;  // may leave [T_min, T_max]: the worker clamps every seed
    ex.coefficients.resize(near->second.coefficients.size());
    for (std::size_t i = 0; i < ex.coefficients.size(); ++i) {
      ex.coefficients[i] = 2.0 * near->second.coefficients[i] - far->second.coefficients[i];
    }
    proto::to_proto(ex, msg->add_seeds());
    ++n;
  }
  return n;
}

}  // namespace trajlut::coordinator
