#include "trajlut/store/grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "trajlut/store/lookup_table.h"

namespace trajlut::lookup {
namespace {

// The ring search keeps its grid index on the stack; no scenario has nearly this many axes
// (a target state has twelve parameters).
constexpr std::size_t kMaxDim = 32;

// Distances within this many grid steps are ties (broken by cell id).
constexpr double kTie = 1e-9;

bool before(const Neighbor& a, const Neighbor& b) {
  if (a.distance < b.distance - kTie) return true;
  if (a.distance > b.distance + kTie) return false;
  return a.cell_id < b.cell_id;
}

}  // namespace

Grid::Grid(const std::vector<Axis>& axes) {
  if (axes.size() > kMaxDim) {
    throw LookupError(ErrorKind::kBadDatabase,
                      "a table of " + std::to_string(axes.size()) + " axes (at most " +
                          std::to_string(kMaxDim) + " are supported)");
  }
  n_cells_ = 1;
  for (const Axis& a : axes) {
    min_.push_back(a.min);
    step_.push_back(a.points > 1 ? (a.max - a.min) / (a.points - 1) : 0.0);
    points_.push_back(a.points);
    n_cells_ *= static_cast<std::uint64_t>(a.points);
  }
  stride_.assign(axes.size(), 1);
  for (std::size_t k = axes.size(); k-- > 1;) {
    stride_[k - 1] = stride_[k] * static_cast<std::uint64_t>(points_[k]);
  }
}

void Grid::to_steps(const double* params, double* out) const {
  for (std::size_t k = 0; k < dim(); ++k) {
    const double u = step_[k] > 0 ? (params[k] - min_[k]) / step_[k] : 0.0;
    out[k] = std::clamp(u, 0.0, static_cast<double>(points_[k] - 1));
  }
}

void Grid::cell_steps(std::uint64_t cell_id, double* out) const {
  for (std::size_t k = 0; k < dim(); ++k) {
    out[k] = static_cast<double>((cell_id / stride_[k]) % static_cast<std::uint64_t>(points_[k]));
  }
}

void Grid::cell_params(std::uint64_t cell_id, double* out) const {
  cell_steps(cell_id, out);
  for (std::size_t k = 0; k < dim(); ++k) out[k] = min_[k] + out[k] * step_[k];
}

std::uint64_t Grid::nearest_cell(const double* params) const {
  std::uint64_t id = 0;
  for (std::size_t k = 0; k < dim(); ++k) {
    const double u = step_[k] > 0 ? (params[k] - min_[k]) / step_[k] : 0.0;
    // Half-way rounds down: the lower index is the lower cell id.
    const double c = std::clamp(std::ceil(u - 0.5), 0.0, static_cast<double>(points_[k] - 1));
    id += static_cast<std::uint64_t>(c) * stride_[k];
  }
  return id;
}

void Grid::nearest_k(const double* params, std::size_t k,
                     const std::function<bool(std::uint64_t)>& accept,
                     std::vector<Neighbor>& out) const {
  out.clear();
  if (k == 0 || n_cells_ == 0) return;
  const std::size_t d = dim();
  std::array<double, kMaxDim> u{};
  std::array<int, kMaxDim> centre{}, lo{}, hi{}, idx{};
  to_steps(params, u.data());
  int max_ring = 0;
  for (std::size_t a = 0; a < d; ++a) {
    centre[a] = static_cast<int>(std::ceil(u[a] - 0.5));
    max_ring = std::max({max_ring, centre[a], points_[a] - 1 - centre[a]});
  }
  for (int ring = 0; ring <= max_ring; ++ring) {
    // Every cell of this ring is at least ring - 0.5 steps away along some axis
    // (|u - centre| <= 0.5 on each axis): once that exceeds the k-th best, stop.
    if (out.size() == k && ring - 0.5 > out.back().distance + kTie) break;
    for (std::size_t a = 0; a < d; ++a) {
      lo[a] = std::max(0, centre[a] - ring);
      hi[a] = std::min(points_[a] - 1, centre[a] + ring);
      idx[a] = lo[a];
    }
    while (true) {
      int cheb = 0;
      std::uint64_t id = 0;
      double d2 = 0;
      for (std::size_t a = 0; a < d; ++a) {
        cheb = std::max(cheb, std::abs(idx[a] - centre[a]));
        id += static_cast<std::uint64_t>(idx[a]) * stride_[a];
        const double e = idx[a] - u[a];
        d2 += e * e;
      }
      if (cheb == ring && accept(id)) {
        const Neighbor candidate{id, std::sqrt(d2)};
        if (out.size() < k || before(candidate, out.back())) {
          if (out.size() == k) out.pop_back();
          out.insert(std::upper_bound(out.begin(), out.end(), candidate, before), candidate);
        }
      }
      // Next index in the ring's box (odometer order, last axis fastest).
      bool advanced = false;
      for (std::size_t a = d; a-- > 0 && !advanced;) {
        if (idx[a] < hi[a]) {
          ++idx[a];
          advanced = true;
        } else {
          idx[a] = lo[a];
        }
      }
      if (!advanced) break;  // every axis wrapped: the box is done
    }
  }
}

}  // namespace trajlut::lookup
