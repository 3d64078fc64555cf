#include "trajlut/store/online_table.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace trajlut::lookup {
namespace {

// The enclosing box has 2^(axes with more than one point) corners; interpolation beyond
// this many axes would visit more corners than a nearest-cell start is worth.
constexpr std::size_t kMaxInterpolatedAxes = 16;

}  // namespace

const char* start_name(StartKind kind) {
  switch (kind) {
    case StartKind::kInterpolated: return "interpolated";
    case StartKind::kNearest: return "nearest";
    case StartKind::kCold: return "cold";
  }
  return "cold";
}

std::shared_ptr<const OnlineTable> OnlineTable::open(const std::string& db_path,
                                                     std::uint64_t job_id) {
  const LookupTable table = LookupTable::open(db_path, job_id);
  std::shared_ptr<OnlineTable> t(new OnlineTable());
  t->job_ = table.job();
  t->grid_ = Grid(t->job_.axes);
  t->files_ = table.job_files();
  const std::size_t n = t->grid_.n_cells();
  t->state_.assign(n, kNone);
  t->cost_.assign(n, 0.0);
  t->T_.assign(n, 0.0);
  table.for_each_solution([&](const LookupTable::Solution& s) {
    if (s.cell_id >= n) {
      throw LookupError(ErrorKind::kBadDatabase, db_path + ": cell " + std::to_string(s.cell_id) +
                                                     " outside the job's grid");
    }
    if (t->coefficients_.empty()) {
      t->n_joints_ = s.n_joints;
      t->n_ctrl_ = s.n_ctrl;
      t->coefficients_.assign(n * s.coefficients->size(), 0.0);
    }
    if (s.n_joints != t->n_joints_ || s.n_ctrl != t->n_ctrl_) {
      throw LookupError(ErrorKind::kBadDatabase,
                        db_path + ": cell " + std::to_string(s.cell_id) +
                            " has a spline of another size than the job's other cells");
    }
    const bool converged = s.status == CellStatus::kConverged;
    t->state_[s.cell_id] = converged ? kConvergedCell : kStoredCell;
    t->cost_[s.cell_id] = s.cost;
    t->T_[s.cell_id] = s.T;
    std::copy(s.coefficients->begin(), s.coefficients->end(),
              t->coefficients_.begin() +
                  static_cast<std::ptrdiff_t>(s.cell_id * s.coefficients->size()));
    ++t->n_stored_;
    if (converged) ++t->n_converged_;
  });
  return t;
}

const double* OnlineTable::coefficients(std::uint64_t cell_id) const {
  const std::size_t nz = static_cast<std::size_t>(n_joints_) * n_ctrl_;
  return coefficients_.data() + cell_id * nz;
}

void OnlineTable::check(const std::vector<double>& params) const {
  if (params.size() != grid_.dim()) {
    throw LookupError(ErrorKind::kBadInput, std::to_string(params.size()) + " parameters for " +
                                                std::to_string(grid_.dim()) + " axes");
  }
  for (const double v : params) {
    if (!std::isfinite(v)) throw LookupError(ErrorKind::kBadInput, "non-finite parameter");
  }
}

void OnlineTable::k_nearest(const std::vector<double>& params, std::size_t k,
                            std::vector<Neighbor>& out, bool converged_only) const {
  check(params);
  const std::uint8_t least = converged_only ? kConvergedCell : kStoredCell;
  grid_.nearest_k(params.data(), k, [&](std::uint64_t id) { return state_[id] >= least; }, out);
}

bool OnlineTable::nearest(const std::vector<double>& params, Neighbor& out) const {
  check(params);
  // The grid point itself, when it converged, is the answer without a search.
  const std::uint64_t id = grid_.nearest_cell(params.data());
  std::array<double, 32> u{}, c{};
  if (converged(id) && grid_.dim() <= u.size()) {
    grid_.to_steps(params.data(), u.data());
    grid_.cell_steps(id, c.data());
    double d2 = 0;
    for (std::size_t a = 0; a < grid_.dim(); ++a) d2 += (u[a] - c[a]) * (u[a] - c[a]);
    // Within half a step on every axis: no other cell is nearer than this one, but one as
    // near with a lower id is possible only on a half-way tie, which the search resolves.
    bool tie = false;
    for (std::size_t a = 0; a < grid_.dim(); ++a) tie |= std::abs(std::abs(u[a] - c[a]) - 0.5) < 1e-9;
    if (!tie) {
      out = {id, std::sqrt(d2)};
      return true;
    }
  }
  thread_local std::vector<Neighbor> found;  // reserved once per thread
  found.reserve(1);
  grid_.nearest_k(params.data(), 1, [&](std::uint64_t cell) { return converged(cell); }, found);
  if (found.empty()) return false;
  out = found.front();
  return true;
}

bool OnlineTable::nearest_start(const std::vector<double>& params, Seed& seed) const {
  Neighbor n;
  if (!nearest(params, n)) return false;
  const double* c = coefficients(n.cell_id);
  seed.T = T_[n.cell_id];
  seed.coefficients.assign(c, c + static_cast<std::size_t>(n_joints_) * n_ctrl_);
  return true;
}

bool OnlineTable::interpolated_start(const std::vector<double>& params, Seed& seed,
                                     const InterpolationLimits& limits) const {
  check(params);
  const std::size_t d = grid_.dim();
  std::array<double, 32> u{};
  std::array<std::uint64_t, 32> stride{};
  std::array<std::size_t, kMaxInterpolatedAxes> axis{};  // the axes with a step
  std::array<int, 32> base{};
  std::array<double, 32> frac{};
  grid_.to_steps(params.data(), u.data());
  std::size_t m = 0;
  for (std::size_t a = d; a-- > 0;) {
    stride[a] = a + 1 < d ? stride[a + 1] * static_cast<std::uint64_t>(grid_.points(a + 1)) : 1;
  }
  for (std::size_t a = 0; a < d; ++a) {
    if (grid_.points(a) < 2) continue;
    if (m == kMaxInterpolatedAxes) return false;
    axis[m++] = a;
    base[a] = std::min(static_cast<int>(std::floor(u[a])), grid_.points(a) - 2);
    frac[a] = u[a] - base[a];
  }
  std::uint64_t base_id = 0;
  for (std::size_t a = 0; a < d; ++a) base_id += static_cast<std::uint64_t>(base[a]) * stride[a];

  // The corners that carry weight; the heaviest converged one is the reference that the
  // others must agree with.
  const std::uint64_t n_corners = std::uint64_t{1} << m;
  // A corner's multilinear weight and cell id (bit j of `corner`: the upper end of axis[j]).
  const auto corner_weight = [&](std::uint64_t corner, std::uint64_t& id) {
    double w = 1;
    id = base_id;
    for (std::size_t j = 0; j < m; ++j) {
      const bool up = (corner >> j) & 1U;
      w *= up ? frac[axis[j]] : 1 - frac[axis[j]];
      if (up) id += stride[axis[j]];
    }
    return w;
  };
  double total = 0, heaviest_w = -1;
  std::uint64_t heaviest = 0;
  for (std::uint64_t corner = 0; corner < n_corners; ++corner) {
    std::uint64_t id = 0;
    const double w = corner_weight(corner, id);
    if (w <= 0 || !converged(id)) continue;
    total += w;
    if (w > heaviest_w) {
      heaviest_w = w;
      heaviest = id;
    }
  }
  if (total <= 0) return false;
  const std::size_t nz = static_cast<std::size_t>(n_joints_) * n_ctrl_;
  const double* ref = coefficients(heaviest);
  double t_min = T_[heaviest], t_max = T_[heaviest], t_sum = 0;
  seed.coefficients.resize(nz);
  std::fill(seed.coefficients.begin(), seed.coefficients.end(), 0.0);
  for (std::uint64_t corner = 0; corner < n_corners; ++corner) {
    std::uint64_t id = 0;
    const double w = corner_weight(corner, id);
    if (w <= 0 || !converged(id)) continue;
    const double* c = coefficients(id);
    for (std::size_t i = 0; i < nz; ++i) {
      if (std::abs(c[i] - ref[i]) > limits.max_coefficient_spread) return false;
      seed.coefficients[i] += w / total * c[i];
    }
    t_min = std::min(t_min, T_[id]);
    t_max = std::max(t_max, T_[id]);
    t_sum += w / total * T_[id];
  }
  if (t_max > limits.max_T_ratio * t_min) return false;
  seed.T = t_sum;
  return true;
}

}  // namespace trajlut::lookup
