#pragma once
// Host-facing batch API, shaped for trajectory optimization.
//
// CONTRACT (draft by the lead; the gpu_collision batch owner may extend it but
// must keep these names and meanings, the planner is written against them):
//
// A CollisionModel lists geometries rigidly attached to bodies (robot links,
// the servicer base, target bodies) and the pairs to check (the collision
// matrix).  One "frame" is one set of body poses X_W_body (one via point of
// one candidate trajectory).  evaluate() computes every pair at every frame in
// one call: n_frames x n_pairs DistanceResults, frame-major
// (out[f * n_pairs + k] is pair k at frame f), optionally reduced.
#include <memory>
#include <string>
#include <vector>

#include "trajlut/gpu_collision/distance_result.h"
#include "trajlut/gpu_collision/primitives.h"

namespace trajlut::collision {

struct GeometrySpec {
  ShapeType type;
  int body;            // index into the per-frame body pose array
  Pose<double> X_BG;   // geometry frame G in body frame B (sphere centre / capsule axis z / box axes)
  double radius = 0;       // sphere, capsule
  double half_length = 0;  // capsule: segment from -half_length to +half_length along G's z
  Vec3<double> half{0, 0, 0};  // obb/aabb half extents (an AABB's body pose rotation is ignored: it stays world-aligned)
};

struct CollisionModel {
  int n_bodies = 0;
  std::vector<GeometrySpec> geometries;
  std::vector<std::pair<int, int>> pairs;  // (geometry A, geometry B) indices
};

enum class Backend { kCpu, kCuda };
enum class Precision { kFloat, kDouble };

class BatchEvaluator {
 public:
  virtual ~BatchEvaluator() = default;
  // X_W_bodies: n_frames * model.n_bodies poses, frame-major.
  // out: n_frames * n_pairs results (resized by the call, reused across calls).
  virtual void evaluate(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                        std::vector<DistanceResult<double>>& out) = 0;
  virtual Backend backend() const = 0;
  virtual Precision precision() const = 0;
  virtual std::string device_name() const = 0;
};

// Creates the evaluator; kCuda throws a clear std::runtime_error when no GPU
// is usable (callers decide on fallback explicitly, never silently).
std::unique_ptr<BatchEvaluator> make_evaluator(const CollisionModel& model, Backend backend,
                                               Precision precision);
// True when a CUDA device is present and this build has the CUDA path.
bool cuda_available();

}  // namespace trajlut::collision
