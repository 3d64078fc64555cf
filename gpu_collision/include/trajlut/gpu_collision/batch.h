#pragma once
// Host-facing batch API, shaped for trajectory optimization.
//
// CONTRACT (draft by the lead; the gpu_collision batch owner may extend it but
// must keep these names and meanings, the planner is written against them):
//
// A CollisionModel lists geometries rigidly attached to bodies (robot links,
// the servicer base, target bodies) and the pairs to check (the collision
// matrix).  One "frame" is one set of body poses X_WB (one via point of
// one candidate trajectory).  evaluate() computes every pair at every frame in
// one call: n_frames x n_pairs DistanceResults, frame-major
// (out[f * n_pairs + k] is pair k at frame f), optionally reduced.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "trajlut/gpu_collision/distance_result.h"
#include "trajlut/gpu_collision/primitives.h"
#include "trajlut/gpu_collision/softmin_rows.h"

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
// What a two-phase call computes: full results (evaluate()), signed
// distances only (evaluate_distances()), or soft-min rows
// (begin_softmin_rows, softmin_rows.h).
enum class ResultMode { kFull, kDistances, kSoftminRows };

// A soft-min rows call's output (layout: softmin_rows.h).
struct SoftminRows {
  std::vector<double> data;
};

// The closest pair of one frame (reduction over all pairs of the model).
// Tie-break: the lowest pair index among equal distances.  A model without
// pairs gives distance = +infinity and pair = -1.
struct FrameMinimum {
  double distance;
  int pair;
};

struct EvaluatorOptions {
  // CPU backend: worker threads over frame chunks (1 = the calling thread
  // only, 0 = std::thread::hardware_concurrency()).  Results are bit-identical
  // for any count: each pair is computed by the same function, no sums cross
  // threads.  Ignored by the CUDA backend.
  int cpu_threads = 1;
};

class BatchEvaluator {
 public:
  virtual ~BatchEvaluator() = default;
  // X_WB: n_frames * model.n_bodies poses, frame-major.
  // out: n_frames * n_pairs results (resized by the call, reused across calls).
  virtual void evaluate(const std::vector<Pose<double>>& X_WB, int n_frames,
                        std::vector<DistanceResult<double>>& out) = 0;
  // Signed distances only (out[f * n_pairs + k]): a tenth of the bytes of
  // evaluate(), for callers that need no witness points.
  virtual void evaluate_distances(const std::vector<Pose<double>>& X_WB, int n_frames,
                                  std::vector<double>& out) = 0;
  // The closest pair per frame (out[f]), reduced on the device.
  virtual void evaluate_min_per_frame(const std::vector<Pose<double>>& X_WB, int n_frames,
                                      std::vector<FrameMinimum>& out) = 0;
  virtual int n_pairs() const = 0;
  virtual Backend backend() const = 0;
  virtual Precision precision() const = 0;
  virtual std::string device_name() const = 0;

  // Two-phase call, so the caller can do CPU work while a GPU computes:
  //   begin_evaluate(X, n, ResultMode::kFull);      ... other work ...  finish(results);
  //   begin_evaluate(X, n, ResultMode::kDistances); ... other work ...  finish(distances);
  // finish() blocks until the results are there and fills `out` exactly as
  // evaluate() / evaluate_distances() on the same poses would (same size,
  // same bits: on every backend those two ARE begin_evaluate + finish, or
  // finish runs them).  Who computes when:
  //  - CUDA: begin_evaluate casts the poses into a pinned buffer and queues the
  //    whole call on the evaluator's stream (every call plan), then returns;
  //    finish synchronizes and converts.  The poses are not read after
  //    begin_evaluate returns.
  //  - CPU: begin_evaluate only checks and records the call; finish computes
  //    (one thread cannot overlap anyway, so computing in finish costs
  //    nothing, writes straight into `out` with no staging buffer or copy, and
  //    reads the poses as late as any backend may).
  // Caller's duties (not checked): X_WB stays alive and unchanged from
  // begin_evaluate until finish returns (the CPU reads it in finish), and `out`
  // is not read by anyone during finish.
  // Misuse throws, and a call that throws std::logic_error changes nothing:
  //  - begin_evaluate while a call is pending: std::logic_error;
  //  - finish with nothing pending, or with the other mode's vector (a
  //    kDistances call finished into DistanceResults or the reverse):
  //    std::logic_error (the pending call stays pending);
  //  - evaluate*, evaluate_min_per_frame while a call is pending:
  //    std::logic_error (on the evaluators make_evaluator makes);
  //  - X_WB.size() != n_frames * n_bodies, n_frames < 0:
  //    std::invalid_argument from begin_evaluate, and nothing is pending.
  // An error while computing (CUDA) is thrown by finish; the call is over
  // then (pending() is false).
  void begin_evaluate(const std::vector<Pose<double>>& X_WB, int n_frames, ResultMode mode);
  void finish(std::vector<DistanceResult<double>>& out);
  void finish(std::vector<double>& out);
  // True between a begin_evaluate that returned and its finish.
  bool pending() const { return pending_; }

  // Soft-min rows computed by the backend itself (softmin_rows.h): the CUDA
  // backend in double does (the rows then cross PCIe instead of every pair's
  // full result, and the host does not chain them); the CPU backend does not
  // (its caller computes them from evaluate()'s results, the same bits).
  // set_softmin_rows validates and keeps the description (std::invalid_argument
  // naming the field; std::logic_error where !supports_softmin_rows() or a
  // call is pending) and returns its id (> 0, new for every call);
  // begin_softmin_rows queues the batch of X_WB and the rows (the inputs
  // are read before it returns; std::logic_error when inputs.rows_id is not
  // the id of the description held, i.e. another problem set its rows on this
  // evaluator since; std::invalid_argument when n_frames or the pose count do
  // not match it); finish(SoftminRows&) fills out.data.  Pending-call rules
  // as for begin_evaluate.  One evaluator holds one description: one problem
  // with device rows per evaluator.
  virtual bool supports_softmin_rows() const { return false; }
  int set_softmin_rows(const SoftminRowSpec& spec);
  void begin_softmin_rows(const std::vector<Pose<double>>& X_WB, int n_frames, const SoftminRowInputs& inputs);
  void finish(SoftminRows& out);

 protected:
  // The recorded call, for the backends' hooks below.
  struct PendingCall {
    const std::vector<Pose<double>>* X_WB;
    int n_frames;
    ResultMode mode;
    SoftminRowInputs rows;  // kSoftminRows only
  };
  // Backend hooks of the two-phase call, called by begin_evaluate / finish
  // after their state checks.  start: check the call (throw to refuse it,
  // nothing becomes pending) and queue it; the default checks nothing (a
  // wrong pose count then surfaces from finish).  complete_*: wait and fill
  // `out`; called with nothing pending any more, so they may call
  // evaluate*(); the defaults do (the synchronous backends' two-phase call).
  virtual void start(const PendingCall& call);
  virtual void complete_full(const PendingCall& call, std::vector<DistanceResult<double>>& out);
  virtual void complete_distances(const PendingCall& call, std::vector<double>& out);
  // Soft-min rows (only where supports_softmin_rows(); the defaults throw std::logic_error).
  virtual void keep_softmin_rows(const SoftminRowSpec& spec);
  virtual void complete_softmin_rows(const PendingCall& call, SoftminRows& out);
  // Throws std::logic_error naming `what` while a two-phase call is pending
  // (for the backends' synchronous calls).
  void check_idle(const char* what) const;

 private:
  void end_pending(ResultMode mode, const char* type);  // finish's checks
  bool pending_ = false;
  PendingCall call_{nullptr, 0, ResultMode::kFull, {}};
  int softmin_rows_id_ = 0;  // of the description held (0: none)
};

// Creates the evaluator; kCuda throws a clear std::runtime_error when no GPU
// is usable (callers decide on fallback explicitly, never silently).  An
// invalid model (index out of range, negative size, NaN) throws
// std::invalid_argument; evaluate() throws std::invalid_argument when
// X_WB.size() != n_frames * n_bodies.  Pose rotations are taken as
// given (not re-orthonormalized).
//
// One evaluator per thread: an evaluator is not thread-safe, but several
// evaluators (each CUDA one with its own stream and buffers) may run
// concurrently from different threads.
std::unique_ptr<BatchEvaluator> make_evaluator(const CollisionModel& model, Backend backend,
                                               Precision precision);
std::unique_ptr<BatchEvaluator> make_evaluator(const CollisionModel& model, Backend backend,
                                               Precision precision, const EvaluatorOptions& options);
// True when a CUDA device is present and this build has the CUDA path.
bool cuda_available();
// Number of CUDA devices this process can use: 0 without a GPU or driver, or
// in a build without the CUDA path.
int cuda_device_count();
// Makes `device` the calling thread's current CUDA device, so that evaluators
// made afterwards on this thread (make_evaluator(kCuda)) and
// cuda_device_name() use it (one worker per GPU).  Throws std::runtime_error
// naming the device and the count when it is not in [0, cuda_device_count()),
// or when the build has no CUDA path.
void set_cuda_device(int device);
// Name of the calling thread's current CUDA device (what a kCuda evaluator
// reports as device_name()); throws std::runtime_error like
// make_evaluator(kCuda) when no GPU is usable or the build has no CUDA.
std::string cuda_device_name();

}  // namespace trajlut::collision
