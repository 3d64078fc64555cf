#pragma once
// CUDA layer of the collision batch (only with TRAJLUT_HAVE_CUDA): kernels'
// launchers for flat pair lists and for the trajectory layout.  Every
// launcher validates its sizes, launches on the given stream, checks the
// launch and throws std::runtime_error (file, line, CUDA's message) on error.
// Pointers named d_* are device memory; calls are asynchronous on `stream`.
#include <cuda_runtime_api.h>

#include <chrono>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/batch_detail.h"
#include "trajlut/gpu_collision/batch_groups.h"
#include "trajlut/gpu_collision/cuda_support.h"

namespace trajlut::collision::cuda {

// Work deferred by the two-pass box kernels (their first pass runs the
// certified fast path, the second the whole pair function on the few pairs
// it could not certify; src/fast_path.cuh): per-launch device counters and
// one list, grown to the worst case (every pair deferred) so nothing is ever
// dropped.  Launches sharing one must go to one stream at a time.
class DeferredList {
 public:
  // Room for `items` entries and `counters` counters, zeroed on `stream`.
  void prepare(std::size_t items, int counters, cudaStream_t stream) {
    items_.reserve(items);
    counters_.reserve(static_cast<std::size_t>(counters));
    TRAJLUT_CUDA_CHECK(cudaMemsetAsync(counters_.data(), 0, counters * sizeof(unsigned), stream));
  }
  unsigned* counter(int i) const { return counters_.data() + i; }
  unsigned* items() const { return items_.data(); }

 private:
  DeviceBuffer<unsigned> counters_;
  DeviceBuffer<unsigned> items_;
};

// Flat lists: d_out[i] = signed_distance(d_a[i], d_b[i]) for i < n, for the
// ten canonical pair types (A's type <= B's type) in float and double.
// `deferred` is used by the box pairs (and by no other type).
template <class A, class B>
void launch_flat(const A* d_a, const B* d_b, std::size_t n, DistanceResult<detail::scalar_t<A>>* d_out,
                 DeferredList& deferred, cudaStream_t stream);
template <class A, class B>
void launch_flat_distance(const A* d_a, const B* d_b, std::size_t n, detail::scalar_t<A>* d_out,
                          DeferredList& deferred, cudaStream_t stream);

// Host vectors in and out, synchronous, buffers allocated per call: for
// checks and tests, not for speed (use the launchers with resident data).
template <class A, class B>
void flat_gpu(const std::vector<A>& a, const std::vector<B>& b,
              std::vector<DistanceResult<detail::scalar_t<A>>>& out);

// Scalars the frame-row kernel copies along with each frame's poses (block f
// copies src[f * per_frame, (f + 1) * per_frame) to dst): the soft-min rows'
// per-frame inputs ride with the poses, with no copy operation of their own.
template <class S>
struct FrameCopy {
  const S* src = nullptr;  // device memory or mapped pinned host memory
  S* dst = nullptr;
  int per_frame = 0;
};

// A CollisionModel resident on the current device, in scalar type S: its pair
// groups (geometry records, pair references).  The trajectory kernels read
// each frame's body poses once into shared memory, place the group's
// geometries there, and compute every pair of the group for those frames.
// Box pairs run in two kernels (fast path, then the few pairs it defers) over
// a device list the model owns: launches of one DeviceModel must go to one
// stream at a time (one model per stream or thread).
template <class S>
class DeviceModel {
 public:
  // Validates like make_evaluator (std::invalid_argument) and throws
  // std::runtime_error when a pair type is missing from this build.
  explicit DeviceModel(const CollisionModel& model);

  int n_bodies() const { return tables_.n_bodies; }
  int n_pairs() const { return tables_.n_pairs; }
  int n_groups() const { return static_cast<int>(groups_.size()); }
  const ModelTables& tables() const { return tables_; }

  // The per-group kernels (throughput: each group's own launch shape, the
  // box pairs in two passes).  Each returns the number of operations it
  // enqueued (kernels and the deferred counters' reset).
  // d_X_W_bodies: n_frames * n_bodies poses, frame-major.
  // d_out[f * n_pairs + k]: pair k at frame f.
  int launch_full(const Pose<S>* d_X_W_bodies, int n_frames, DistanceResult<S>* d_out, cudaStream_t stream) const;
  int launch_distances(const Pose<S>* d_X_W_bodies, int n_frames, S* d_out, cudaStream_t stream) const;
  // d_out[g * n_frames + f]: the closest pair of group g at frame f (pair =
  // model pair index; tie-break: lowest index).  merge_group_minima() gives
  // the per-frame minimum over all groups.
  int launch_min_per_frame(const Pose<S>* d_X_W_bodies, int n_frames, detail::MinCandidate<S>* d_out,
                           cudaStream_t stream) const;

  // The frame-row kernel (latency: one launch for the whole model, one block
  // per frame; frame_row_kernels.cuh), same output layout and bits as
  // launch_full / launch_distances.  The pointers may be pinned host memory
  // (PinnedBuffer::device_data(): zero-copy, no separate copy operation).
  // Throws std::runtime_error when !frame_rows_fit() (a frame's poses,
  // primitives and row exceed the block's shared memory).  One operation.
  // launch_rows_full also copies `copy` frame by frame (FrameCopy).
  int launch_rows_full(const Pose<S>* X_WB, int n_frames, DistanceResult<S>* out, cudaStream_t stream,
                       const FrameCopy<S>& copy = {}) const;
  int launch_rows_distances(const Pose<S>* X_WB, int n_frames, S* out, cudaStream_t stream) const;
  bool frame_rows_fit() const { return rows_fit_; }
  const FrameRowLayout& frame_row_layout() const { return rows_; }

 private:
  struct Group {
    ShapeType type_a;
    ShapeType type_b;
    int n_a;
    int n_b;
    int n_p;
    DeviceBuffer<detail::GeometryRecord<S>> geoms_a;
    DeviceBuffer<detail::GeometryRecord<S>> geoms_b;
    DeviceBuffer<PairRef> pairs;
  };
  template <int kMode>
  int launch(const Pose<S>* d_X_W_bodies, int n_frames, void* d_out, cudaStream_t stream) const;
  template <class Out>
  int launch_rows(const Pose<S>* X_WB, int n_frames, Out* out, cudaStream_t stream,
                  const FrameCopy<S>& copy) const;

  ModelTables tables_;
  std::vector<Group> groups_;
  int device_;
  // Two-pass groups' deferred work: a counter per group, one list reused group after group.
  mutable DeferredList deferred_;
  FrameRowLayout rows_;
  bool rows_fit_ = false;  // both row kernels' shared memory within the device's per-block limit
};

// out[f] = the best of group_minima[g * n_frames + f] over groups g, in the
// order of detail::better; +infinity and -1 when there are no groups.
template <class S>
void merge_group_minima(const detail::MinCandidate<S>* group_minima, int n_groups, int n_frames,
                        std::vector<FrameMinimum>& out);

// Soft-min rows (softmin_rows.h) from full double results in device memory:
// one warp per row (src/softmin_rows.cu).  The tables are a SoftminRowSpec on
// the device; d_inputs holds the call's SoftminRowInputs frame by frame
// (softmin_row_inputs_per_frame doubles each: axis 3 x njp, origin 3 x njp,
// then the target's 9 when it has target sides); out (device or mapped pinned
// host memory) gets softmin_rows_size() doubles.  One operation.
struct SoftminRowArgs {
  int n_rows, n_frames, n_pairs, njp, n_points, inputs_per_frame;
  double beta;
  const int* row_pair;
  const int* row_via_end;
  const RowSide* side;
  const int* side_body;
  const long long* moves;
  const long long* revolute;
  const double* N;
  const int* basis_lo;
  const int* basis_hi;
  const double* s_via;
};
inline int softmin_row_inputs_per_frame(const SoftminRowSpec& spec) {
  return 6 * spec.njp + (spec.has_target_sides() ? 9 : 0);
}
void launch_softmin_rows(const SoftminRowArgs& args, const DistanceResult<double>* d_full, const double* d_inputs,
                         double* out, cudaStream_t stream);

// How a CUDA evaluator's call runs.  The planner's calls (30-40 frames) are
// latency-bound: every operation on the stream (a kernel, a copy, a reset)
// and the final synchronize costs microseconds whatever its size.
//  kernels: kPerGroup: a launch per pair group (box pairs: a counter reset
//           and two passes), the throughput layout; kFrameRows: one launch
//           for the whole model (DeviceModel::launch_rows_*); kAuto:
//           frame rows up to kFrameRowsMaxFrames frames when they fit, else
//           per group.  Per-frame minima always run per group.
//  io:      kCopy: the poses copied up and the results copied down on the
//           stream; kMapped: the kernels read the poses from and write the
//           results to pinned host memory in place (no copy operations; with
//           the frame rows every block writes one contiguous row); kAuto:
//           mapped with frame rows, copies with per-group kernels (whose
//           scattered stores would cross PCIe piecemeal).
//  launch:  kAuto: the soft-min rows call of frame rows with mapped io (its
//           frame-row and rows kernels, nothing else on the stream) is
//           captured once as a CUDA graph and relaunched as one operation
//           while its arguments stay the same (captured again when they
//           change: new rows, a buffer that grew); kStream: every kernel
//           launched on the stream at every call.
enum class CallKernels { kAuto, kPerGroup, kFrameRows };
enum class CallIo { kAuto, kCopy, kMapped };
enum class CallLaunch { kAuto, kStream };
struct CallPlan {
  CallKernels kernels = CallKernels::kAuto;
  CallIo io = CallIo::kAuto;
  CallLaunch launch = CallLaunch::kAuto;
};
// Plan names "KERNELS/IO[/LAUNCH]" with KERNELS auto, per-group or
// frame-rows, IO auto, copy or mapped and LAUNCH auto or stream ("auto"
// alone: auto/auto; call_plan_name writes LAUNCH only when it is stream),
// for benchmarks and the environment variable below.  parse_call_plan
// throws std::invalid_argument naming the valid words.
CallPlan parse_call_plan(const std::string& name);
std::string call_plan_name(const CallPlan& plan);
// The programs' plan, auto/auto (one frame-row kernel with mapped io up to
// kFrameRowsMaxFrames frames, per-group kernels beyond): the plan that
// trajlut-gpu-check verifies bit-identical in double against the CPU (as it
// does every plan), the one the planner's GPU-vs-CPU agreement runs with,
// and the fastest at the planner's sizes; the rows call goes as a graph
// (CallLaunch::kAuto), checked the same way.  Timings: docs/performance.md,
// trajlut-bench-gpu-call.
//
inline constexpr CallPlan kVerifiedCallPlan{CallKernels::kAuto, CallIo::kAuto, CallLaunch::kAuto};
// The plan of the evaluators make_evaluator(kCuda) makes: that of the
// environment variable TRAJLUT_CUDA_CALL when it is set and not empty (to
// A/B whole programs, e.g. the planner, on one build:
// bench/collision/gpu-call-ab.sh), else kVerifiedCallPlan.
CallPlan default_call_plan();

// Up to this many frames a frame-row launch is a few waves of blocks on an
// H100 (132 SMs); beyond, the per-group kernels (8 pairs a thread, the box
// fast path alone in the first pass) give more pairs per second.
inline constexpr int kFrameRowsMaxFrames = 512;

// What one call did and where its time went (host clocks; the device stages
// from CUDA events only with set_profiling(true), which adds those events'
// cost to the call).
struct CallProfile {
  CallKernels kernels = CallKernels::kAuto;  // as resolved for this call
  CallIo io = CallIo::kAuto;
  int operations = 0;  // enqueued on the stream: copies, resets and kernels
  std::size_t bytes_up = 0, bytes_down = 0;  // copied or read/written in place across PCIe
  double prepare_us = 0;  // host: the device selected for the thread, then the poses cast into the pinned buffer
  double select_us = 0;   // ... of which cudaSetDevice
  double enqueue_us = 0;  // host: the CUDA calls that queue the work
  double wait_us = 0;     // host: in cudaStreamSynchronize
  double finish_us = 0;   // host: results out of the pinned buffer into the caller's vector
  bool graph = false;     // the kernels went as one captured graph (CallLaunch::kAuto)
  bool captured = false;  // ... captured during this call (its first, or its arguments changed)
  float upload_us = -1, kernels_us = -1, download_us = -1;  // device (events), -1 when not profiled
};

// The CUDA BatchEvaluator (make_evaluator(kCuda) makes one with the default
// plan), public for benchmarks and checks that pick the plan or read the
// profile.  Two-phase calls (BatchEvaluator::begin_evaluate): begin casts
// the poses into the pinned buffer and queues the whole call on the stream
// (upload, kernels, download, for every plan) and returns; finish
// synchronizes and converts.  evaluate() / evaluate_distances() are
// begin_evaluate + finish.  The profile's enqueue_us is begin's CUDA calls,
// wait_us the time finish spent in the synchronize (what the caller's own
// work between the two did not hide).
template <class S>
class CudaEvaluator final : public BatchEvaluator {
 public:
  explicit CudaEvaluator(const CollisionModel& model, CallPlan plan = {});
  // Waits for a call still in flight (one begun and never finished, or one
  // whose begin threw after queueing work): its kernels write the pinned
  // buffers freed next.
  ~CudaEvaluator() override;

  void evaluate(const std::vector<Pose<double>>& X_WB, int n_frames,
                std::vector<DistanceResult<double>>& out) override;
  void evaluate_distances(const std::vector<Pose<double>>& X_WB, int n_frames,
                          std::vector<double>& out) override;
  void evaluate_min_per_frame(const std::vector<Pose<double>>& X_WB, int n_frames,
                              std::vector<FrameMinimum>& out) override;
  int n_pairs() const override { return model_.n_pairs(); }
  Backend backend() const override { return Backend::kCuda; }
  bool supports_softmin_rows() const override { return std::is_same_v<S, double>; }
  Precision precision() const override;
  std::string device_name() const override;

  void set_profiling(bool on) { profiling_ = on; }
  const CallProfile& last_profile() const { return profile_; }
  const CallPlan& plan() const { return plan_; }
  const DeviceModel<S>& device_model() const { return model_; }

 protected:
  void start(const PendingCall& call) override;
  void complete_full(const PendingCall& call, std::vector<DistanceResult<double>>& out) override;
  void complete_distances(const PendingCall& call, std::vector<double>& out) override;
  void keep_softmin_rows(const SoftminRowSpec& spec) override;
  void complete_softmin_rows(const PendingCall& call, SoftminRows& out) override;

 private:
  struct Resolved {
    bool rows;
    bool mapped;
  };
  Resolved resolve(int n_frames, bool rows_possible) const;
  void enqueue(const PendingCall& call);  // start's body
  void drain_stream() noexcept;
  const Pose<S>* upload(const std::vector<Pose<double>>& X_WB, bool mapped);
  template <class T>
  void enqueue_download(PinnedBuffer<T>& host, const DeviceBuffer<T>& device, std::size_t n, bool mapped);
  void wait();
  void mark(int stage);

  const DeviceModel<S> model_;  // first: throws before anything else is allocated when no GPU
  const CallPlan plan_;
  int device_ = 0;
  bool can_map_ = false;  // the device reads and writes pinned host memory in place
  const Stream stream_;
  PinnedBuffer<Pose<S>> h_poses_;
  DeviceBuffer<Pose<S>> d_poses_;
  PinnedBuffer<DistanceResult<S>> h_full_;
  DeviceBuffer<DistanceResult<S>> d_full_;
  PinnedBuffer<S> h_dist_;
  DeviceBuffer<S> d_dist_;
  PinnedBuffer<detail::MinCandidate<S>> h_min_;
  DeviceBuffer<detail::MinCandidate<S>> d_min_;
  // Soft-min rows: the description (host and device copies), the call's
  // packed inputs (pinned, copied up) and the rows (pinned; written in place
  // when the device can map host memory, else copied down).
  struct RowTables {
    SoftminRowSpec spec;
    DeviceBuffer<int> row_pair, row_via_end, side_body, basis_lo, basis_hi;
    DeviceBuffer<RowSide> side;
    DeviceBuffer<long long> moves, revolute;
    DeviceBuffer<double> N, s_via;
  } rows_;
  PinnedBuffer<double> h_rows_in_, h_rows_out_;
  DeviceBuffer<double> d_rows_in_, d_rows_out_;
  void enqueue_softmin_rows(const PendingCall& call);
  // The rows call's two kernels as a graph (CallLaunch::kAuto), and what
  // they were captured with: the same key relaunches it.  rows_id: the
  // description's id (BatchEvaluator::set_softmin_rows, new for every
  // description, so new tables and kernel arguments).
  struct RowsGraphKey {
    int rows_id = 0, n_frames = 0;
    const void *poses = nullptr, *full = nullptr, *inputs_src = nullptr, *inputs_dst = nullptr, *out = nullptr;
    bool operator==(const RowsGraphKey& o) const {
      return rows_id == o.rows_id && n_frames == o.n_frames && poses == o.poses && full == o.full &&
             inputs_src == o.inputs_src && inputs_dst == o.inputs_dst && out == o.out;
    }
  };
  CapturedGraph rows_graph_;
  RowsGraphKey rows_graph_key_;
  bool profiling_ = false;
  // profiling_ as it was when the call in flight was queued: wait() reads the
  // events only if they were recorded (set_profiling between begin_evaluate
  // and finish changes the next call, not this one).
  bool call_profiled_ = false;
  CallProfile profile_;
  std::chrono::steady_clock::time_point enqueue_start_;  // the poses cast, the first CUDA call next
  Event stage_[4];  // before upload, after upload, after kernels, after download (profiling only)
};

}  // namespace trajlut::collision::cuda
