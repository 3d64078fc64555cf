// The frame-row kernel's host-side plan (frame_row_layout, batch_groups.h):
// the CUDA kernel (trajlut/gpu_collision/frame_row_kernels.cuh) trusts it for
// where each warp's pairs and each group's primitives are, so a wrong offset
// would silently overwrite shared memory; the kernel itself runs only on a
// GPU (trajlut-gpu-check, trajlut-bench-gpu-call).  Everything here is
// integer bookkeeping: exact comparisons, no tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "trajlut/test_support/random_scene.h"
#include "trajlut/gpu_collision/batch_groups.h"

namespace trajlut::collision {
namespace {

using testing::RandomScene;

struct Region {
  std::size_t begin, end;
};

// The kernel's mapping of (warp, lane) to a group's pair, as
// frame_row_kernels.cuh walks it: the warp's group is the last one whose
// first warp is <= w, its pair k = (w - warp_begin) * 32 + lane when k < n_p.
// Returns, per model pair, how many (warp, lane) slots compute it.
std::vector<int> pairs_computed(const ModelTables& t, const FrameRowLayout& l) {
  std::vector<int> count(t.n_pairs, 0);
  for (int w = 0; w < l.n_warps; ++w) {
    std::size_t gi = 0;
    while (gi + 1 < l.groups.size() && l.groups[gi + 1].warp_begin <= w) ++gi;
    for (int lane = 0; lane < kFrameRowWarp; ++lane) {
      const int k = (w - l.groups[gi].warp_begin) * kFrameRowWarp + lane;
      if (k < static_cast<int>(t.groups[gi].pairs.size())) ++count[t.groups[gi].pairs[k].pair];
    }
  }
  return count;
}

template <class S>
void check_layout(const CollisionModel& model) {
  const ModelTables t = build_tables(model);
  const FrameRowLayout l = frame_row_layout<S>(t);
  ASSERT_EQ(l.groups.size(), t.groups.size());
  EXPECT_EQ(l.n_pairs, t.n_pairs);

  // Warps: consecutive, ceil(n_p / 32) per group, no warp shared by two groups.
  int next_warp = 0;
  for (std::size_t gi = 0; gi < t.groups.size(); ++gi) {
    const int n_p = static_cast<int>(t.groups[gi].pairs.size());
    EXPECT_EQ(l.groups[gi].warp_begin, next_warp) << "group " << gi;
    EXPECT_EQ(l.groups[gi].n_warps, (n_p + 31) / 32) << "group " << gi;
    next_warp += l.groups[gi].n_warps;
  }
  EXPECT_EQ(l.n_warps, next_warp);
  // Every pair of the model computed by exactly one thread of the block.
  const std::vector<int> count = pairs_computed(t, l);
  for (int p = 0; p < t.n_pairs; ++p) EXPECT_EQ(count[p], 1) << "pair " << p;

  // Shared memory: poses, then each group's A and B primitives, then the row;
  // in that order, 16-byte aligned, disjoint, inside shared_bytes().
  std::vector<Region> regions{{0, static_cast<std::size_t>(t.n_bodies) * sizeof(Pose<S>)}};
  for (std::size_t gi = 0; gi < t.groups.size(); ++gi) {
    const PairGroup& g = t.groups[gi];
    visit_pair_type<S>(g.type_a, g.type_b, [&](auto pa, auto pb) {
      regions.push_back({l.groups[gi].placed_a, l.groups[gi].placed_a + g.geoms_a.size() * sizeof(pa)});
      regions.push_back({l.groups[gi].placed_b, l.groups[gi].placed_b + g.geoms_b.size() * sizeof(pb)});
    });
  }
  const std::size_t row_bytes = static_cast<std::size_t>(t.n_pairs) * sizeof(DistanceResult<S>);
  regions.push_back({l.row_offset, l.row_offset + row_bytes});
  EXPECT_EQ(l.shared_bytes(sizeof(DistanceResult<S>)), l.row_offset + row_bytes);
  EXPECT_EQ(l.shared_bytes(sizeof(S)), l.row_offset + static_cast<std::size_t>(t.n_pairs) * sizeof(S));
  for (std::size_t i = 0; i < regions.size(); ++i) {
    EXPECT_EQ(regions[i].begin % kFrameRowAlign, 0u) << "region " << i;
    if (i > 0) {
      EXPECT_GE(regions[i].begin, regions[i - 1].end) << "region " << i << " overlaps the one before";
    }
  }
  // No padding beyond the alignment: the layout wastes < 16 bytes a region.
  EXPECT_LT(l.row_offset, regions[regions.size() - 2].end + kFrameRowAlign);
}

TEST(FrameRowLayout, RandomModelWithEveryPairType) {
  RandomScene scene(31);
  const CollisionModel model = scene.model(12, 48);  // all ten canonical pair types, ~1,000 pairs
  ASSERT_EQ(build_tables(model).groups.size(), 10u);
  check_layout<float>(model);
  check_layout<double>(model);
}

TEST(FrameRowLayout, GroupsOfSizesAroundWarpBoundaries) {
  // Groups of exactly 31, 32, 33, 65 and 1 pairs (each a fan of k geometries
  // against one), every other pair listed in reverse (swap): the warp count
  // rounds up per group and no warp crosses into the next group.
  const std::pair<ShapeType, ShapeType> types[] = {{ShapeType::kSphere, ShapeType::kCapsule},
                                                   {ShapeType::kSphere, ShapeType::kObb},
                                                   {ShapeType::kCapsule, ShapeType::kObb},
                                                   {ShapeType::kObb, ShapeType::kAabb},
                                                   {ShapeType::kAabb, ShapeType::kAabb}};
  const int sizes[] = {31, 32, 33, 65, 1};
  CollisionModel model;
  model.n_bodies = 2;
  const auto add = [&](ShapeType type, int body) {
    GeometrySpec g{type, body, Pose<double>::identity()};
    g.radius = 0.1;
    g.half_length = 0.2;
    g.half = {0.1, 0.2, 0.3};
    model.geometries.push_back(g);
    return static_cast<int>(model.geometries.size()) - 1;
  };
  for (int t = 0; t < 5; ++t) {
    const int hub = add(types[t].second, 0);
    for (int k = 0; k < sizes[t]; ++k) {
      const int spoke = add(types[t].first, 1);
      model.pairs.push_back(k % 2 == 0 ? std::pair{spoke, hub} : std::pair{hub, spoke});
    }
  }
  const ModelTables t = build_tables(model);
  ASSERT_EQ(t.groups.size(), 5u);
  std::vector<int> got;
  for (const PairGroup& g : t.groups) got.push_back(static_cast<int>(g.pairs.size()));
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<int>{1, 31, 32, 33, 65}));
  EXPECT_EQ(frame_row_layout<double>(t).n_warps, 1 + 1 + 1 + 2 + 3);
  check_layout<double>(model);
  check_layout<float>(model);
}

TEST(FrameRowLayout, SmallRandomModels) {
  for (const int seed : {1, 2, 3, 4, 5, 6}) {
    RandomScene scene(seed);
    for (const int n_geoms : {2, 5, 9, 13, 20}) {
      const CollisionModel model = scene.model(n_geoms, n_geoms);
      check_layout<double>(model);
      check_layout<float>(model);
    }
  }
}

TEST(FrameRowLayout, ModelWithoutPairs) {
  CollisionModel model;
  model.n_bodies = 3;
  GeometrySpec s{ShapeType::kSphere, 0, Pose<double>::identity()};
  s.radius = 0.1;
  model.geometries = {s, s};
  const FrameRowLayout l = frame_row_layout<double>(build_tables(model));
  EXPECT_EQ(l.n_warps, 0);
  EXPECT_TRUE(l.groups.empty());
  EXPECT_EQ(l.row_offset, align_up(3 * sizeof(Pose<double>), kFrameRowAlign));
  EXPECT_EQ(l.shared_bytes(sizeof(DistanceResult<double>)), l.row_offset);
}

}  // namespace
}  // namespace trajlut::collision
