#include "job_grid.h"

#include <algorithm>
#include <stdexcept>

#include "trajlut/common/scenario.h"
#include "trajlut/store/fnv.h"

namespace trajlut::coordinator {

namespace {

// More cells than this is a mistyped grid, not a table (and would not fit the
// coordinator's per-cell state in memory).
constexpr std::int64_t kMaxCells = 50'000'000;

}  // namespace

std::string spec_hash(const proto::JobSpec& spec, int planner_version) {
  store::Fnv1a64 h;
  if (planner_version >= 2) h.field("planner " + std::to_string(planner_version));
  h.field(spec.scenario().yaml());
  // files() is a map with unspecified iteration order: sort the keys.
  std::vector<std::string> paths;
  for (const auto& [path, content] : spec.scenario().files()) paths.push_back(path);
  std::sort(paths.begin(), paths.end());
  h.field(std::to_string(paths.size()));
  for (const std::string& p : paths) h.field(p).field(spec.scenario().files().at(p));
  // Counts first, so the file list and the grid cannot run into each other.
  h.field(std::to_string(spec.grid().points_size()));
  for (const int n : spec.grid().points()) h.field(std::to_string(n));
  // The default table adds nothing, so its hashes are those of earlier builds.
  if (spec.table() == proto::TABLE_SINGLE_PASS) h.field("table single-pass");
  return h.hex();
}

NewJob build_job(const proto::JobSpec& spec, bool enumerate) {
  if (spec.scenario().yaml().empty()) throw std::invalid_argument("scenario.yaml: empty");
  trajlut::ScenarioSource source;
  source.path = spec.scenario().name().empty() ? "<submitted scenario>" : spec.scenario().name();
  source.yaml = spec.scenario().yaml();
  for (const auto& [path, content] : spec.scenario().files()) source.files[path] = content;
  trajlut::Scenario scenario = [&source] {
    try {
      return trajlut::parse_scenario(source);
    } catch (const std::exception& e) {
      throw std::invalid_argument(e.what());
    }
  }();
  const auto& points = spec.grid().points();
  if (!points.empty()) {
    if (static_cast<std::size_t>(points.size()) != scenario.axes.size()) {
      throw std::invalid_argument("grid.points: " + std::to_string(points.size()) +
                                  " values for " + std::to_string(scenario.axes.size()) +
                                  " scenario axes");
    }
    for (int i = 0; i < points.size(); ++i) {
      if (points[i] < 1) {
        throw std::invalid_argument("grid.points[" + std::to_string(i) + "] (axis " +
                                    scenario.axes[i].name + "): must be >= 1");
      }
      GridAxis& axis = scenario.axes[i];
      axis.n = points[i];
      // A single point sits at lo (GridAxis's rule); keep lo == hi as it requires.
      if (axis.n == 1) axis.hi = axis.lo;
    }
  }
  std::int64_t n_cells = 1;
  for (const GridAxis& a : scenario.axes) {
    n_cells *= a.n;
    if (n_cells > kMaxCells) {
      throw std::invalid_argument("grid: more than " + std::to_string(kMaxCells) + " cells");
    }
  }
  if (scenario.n_cells() != n_cells) {
    throw std::logic_error("scenario cell count disagrees with its axes");
  }
  NewJob job;
  job.name = spec.name().empty() ? (scenario.name.empty() ? source.path : scenario.name) : spec.name();
  job.spec_hash = spec_hash(spec);
  job.table_mode = spec.table() == proto::TABLE_SINGLE_PASS ? "single-pass" : "neighbour-consistent";
  job.scenario = spec.scenario();
  for (const GridAxis& a : scenario.axes) job.axes.push_back({a.name, a.lo, a.hi, a.n});
  if (!enumerate) return job;
  job.cell_params.reserve(static_cast<std::size_t>(n_cells));
  for (std::int64_t c = 0; c < n_cells; ++c) job.cell_params.push_back(scenario.cell_params(c));
  return job;
}

std::int64_t n_cells_of(const std::vector<AxisRow>& axes) {
  std::int64_t n = 1;
  for (const AxisRow& a : axes) n *= a.points;
  return n;
}

std::vector<std::vector<double>> cell_params_of(const std::vector<AxisRow>& axes, std::int64_t first,
                                                std::int64_t count) {
  std::vector<GridAxis> grid;
  for (const AxisRow& a : axes) grid.push_back({a.name, a.min, a.max, a.points});
  std::vector<std::vector<double>> out(static_cast<std::size_t>(count));
  for (std::int64_t i = 0; i < count; ++i) {
    // Row-major, last axis fastest (Scenario::cell_indices).
    std::int64_t rest = first + i;
    std::vector<double>& p = out[static_cast<std::size_t>(i)];
    p.resize(grid.size());
    for (std::size_t k = grid.size(); k-- > 0;) {
      p[k] = grid[k].value(static_cast<int>(rest % grid[k].n));
      rest /= grid[k].n;
    }
  }
  return out;
}

Grid::Grid(std::vector<int> points) : points_(std::move(points)), stride_(points_.size(), 1) {
  for (std::size_t i = points_.size(); i-- > 0;) {
    stride_[i] = n_cells_;
    n_cells_ *= points_[i];
  }
}

std::vector<int> Grid::indices(std::int64_t cell) const {
  std::vector<int> idx(points_.size());
  for (std::size_t i = 0; i < points_.size(); ++i) {
    idx[i] = static_cast<int>((cell / stride_[i]) % points_[i]);
  }
  return idx;
}

std::int64_t Grid::rank(std::int64_t cell) const {
  std::int64_t r = 0;
  for (const int i : indices(cell)) r += i;
  return r;
}

std::vector<Grid::AxisRay> Grid::rays(std::int64_t cell) const {
  std::vector<AxisRay> out;
  const std::vector<int> idx = indices(cell);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (idx[i] > 0) out.push_back({cell - stride_[i], idx[i] > 1 ? cell - 2 * stride_[i] : -1});
    if (idx[i] + 1 < points_[i]) out.push_back({cell + stride_[i], idx[i] + 2 < points_[i] ? cell + 2 * stride_[i] : -1});
  }
  return out;
}

std::vector<std::int64_t> Grid::neighbours(std::int64_t cell) const {
  std::vector<std::int64_t> out;
  const std::vector<int> idx = indices(cell);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (idx[i] > 0) out.push_back(cell - stride_[i]);
    if (idx[i] + 1 < points_[i]) out.push_back(cell + stride_[i]);
  }
  return out;
}

}  // namespace trajlut::coordinator
