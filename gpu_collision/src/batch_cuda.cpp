// CUDA backend of BatchEvaluator: a resident DeviceModel, one stream, and
// pinned host / device buffers that grow on demand and are reused.
// begin_evaluate (start) queues a whole call and finish (complete_*) waits
// for it, so the caller may work in between; evaluate() is the two back to
// back.  A call of the auto plan on the planner's sizes is one kernel and
// one synchronize: the kernel reads the poses from and writes the results to
// pinned host memory (batch_cuda.h, CallPlan).  Programs run the per-group
// plan until the auto plan has been checked and timed on a GPU
// (default_call_plan).
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "batch_impl.h"
#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision {
namespace cuda {
namespace {

double us_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

}  // namespace

using Clock = std::chrono::steady_clock;

template <class S>
CudaEvaluator<S>::CudaEvaluator(const CollisionModel& model, CallPlan plan) : model_(model), plan_(plan) {
  TRAJLUT_CUDA_CHECK(cudaGetDevice(&device_));
  const cudaDeviceProp& props = device_properties(device_);
  can_map_ = props.canMapHostMemory != 0 && props.unifiedAddressing != 0;
  if (plan_.io == CallIo::kMapped && !can_map_)
    throw std::runtime_error(std::string("CudaEvaluator: CallIo::kMapped asked for, but ") + props.name +
                             " cannot read and write pinned host memory in place (no unified addressing)");
  if (plan_.kernels == CallKernels::kFrameRows && !model_.frame_rows_fit())
    throw std::runtime_error("CudaEvaluator: CallKernels::kFrameRows asked for, but one frame of this model needs " +
                             std::to_string(model_.frame_row_layout().shared_bytes(sizeof(DistanceResult<S>))) +
                             " bytes of shared memory, more than a block may have");
}

template <class S>
Precision CudaEvaluator<S>::precision() const {
  return std::is_same_v<S, float> ? Precision::kFloat : Precision::kDouble;
}

template <class S>
std::string CudaEvaluator<S>::device_name() const {
  return device_properties(device_).name;
}

template <class S>
typename CudaEvaluator<S>::Resolved CudaEvaluator<S>::resolve(int n_frames, bool rows_possible) const {
  bool rows = false;
  switch (plan_.kernels) {
    case CallKernels::kPerGroup: rows = false; break;
    case CallKernels::kFrameRows: rows = rows_possible; break;
    case CallKernels::kAuto: rows = rows_possible && model_.frame_rows_fit() && n_frames <= kFrameRowsMaxFrames; break;
  }
  bool mapped = false;
  switch (plan_.io) {
    case CallIo::kCopy: mapped = false; break;
    case CallIo::kMapped: mapped = true; break;
    case CallIo::kAuto: mapped = rows && can_map_; break;
  }
  return {rows, mapped};
}

template <class S>
void CudaEvaluator<S>::mark(int stage) {
  if (call_profiled_) stage_[stage].record(stream_.get());
}

// Casts the poses (to S) into the pinned buffer and, unless the kernels read
// them there in place, copies them to the device on the stream.  Returns
// the poses' address for the kernels.  The caller has checked the pose count.
template <class S>
const Pose<S>* CudaEvaluator<S>::upload(const std::vector<Pose<double>>& X_W_bodies, bool mapped) {
  const auto t0 = Clock::now();
  call_profiled_ = profiling_;
  TRAJLUT_CUDA_CHECK(cudaSetDevice(device_));  // the calling thread may not be the constructing one
  const std::size_t n = X_W_bodies.size();
  h_poses_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) h_poses_.data()[i] = cast_pose<S>(X_W_bodies[i]);
  enqueue_start_ = Clock::now();
  profile_.prepare_us = us_between(t0, enqueue_start_);
  profile_.bytes_up = n * sizeof(Pose<S>);
  mark(0);
  const Pose<S>* poses = h_poses_.device_data();
  if (!mapped) {
    d_poses_.reserve(n);
    if (n > 0) {
      TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(d_poses_.data(), h_poses_.data(), n * sizeof(Pose<S>),
                                         cudaMemcpyHostToDevice, stream_.get()));
      ++profile_.operations;
    }
    poses = d_poses_.data();
  }
  mark(1);
  return poses;
}

// Queues the results' copy down (unless the kernels write them in place).
template <class S>
template <class T>
void CudaEvaluator<S>::enqueue_download(PinnedBuffer<T>& host, const DeviceBuffer<T>& device, std::size_t n,
                                        bool mapped) {
  mark(2);
  if (!mapped && n > 0) {
    TRAJLUT_CUDA_CHECK(
        cudaMemcpyAsync(host.data(), device.data(), n * sizeof(T), cudaMemcpyDeviceToHost, stream_.get()));
    ++profile_.operations;
  }
  mark(3);
  profile_.bytes_down = n * sizeof(T);
  profile_.enqueue_us = us_between(enqueue_start_, Clock::now());
}

// Waits for the stream: the queued call is done, its results in the pinned buffer.
template <class S>
void CudaEvaluator<S>::wait() {
  const auto t0 = Clock::now();
  stream_.synchronize();
  profile_.wait_us = us_between(t0, Clock::now());
  if (call_profiled_) {
    profile_.upload_us = 1e3f * stage_[1].elapsed_ms_since(stage_[0]);
    profile_.kernels_us = 1e3f * stage_[2].elapsed_ms_since(stage_[1]);
    profile_.download_us = 1e3f * stage_[3].elapsed_ms_since(stage_[2]);
  } else {
    profile_.upload_us = profile_.kernels_us = profile_.download_us = -1;
  }
}

template <class S>
CudaEvaluator<S>::~CudaEvaluator() {
  cudaStreamSynchronize(stream_.get());  // nothing to report an error to from a destructor
}

// A CUDA call failed after part of a call was queued: let the queued part end
// before the exception leaves, so that no later call's host writes (the poses'
// cast, a buffer's reserve) race with it.  Its own error is the one reported.
template <class S>
void CudaEvaluator<S>::drain_stream() noexcept {
  cudaStreamSynchronize(stream_.get());
}

// The whole call on the stream; nothing waits for it here.
template <class S>
void CudaEvaluator<S>::start(const PendingCall& call) {
  detail::check_pose_count(call.X_W_bodies->size(), call.n_frames, model_.n_bodies());  // before profile_ changes
  try {
    enqueue(call);
  } catch (...) {
    drain_stream();
    throw;
  }
}

template <class S>
void CudaEvaluator<S>::enqueue(const PendingCall& call) {
  const Resolved how = resolve(call.n_frames, true);
  profile_ = {how.rows ? CallKernels::kFrameRows : CallKernels::kPerGroup, how.mapped ? CallIo::kMapped : CallIo::kCopy};
  const Pose<S>* poses = upload(*call.X_W_bodies, how.mapped);
  const std::size_t n = static_cast<std::size_t>(call.n_frames) * model_.n_pairs();
  if (call.mode == ResultMode::kFull) {
    h_full_.reserve(n);
    if (!how.mapped) d_full_.reserve(n);
    DistanceResult<S>* results = how.mapped ? h_full_.device_data() : d_full_.data();
    profile_.operations += how.rows ? model_.launch_rows_full(poses, call.n_frames, results, stream_.get())
                                    : model_.launch_full(poses, call.n_frames, results, stream_.get());
    enqueue_download(h_full_, d_full_, n, how.mapped);
  } else {
    h_dist_.reserve(n);
    if (!how.mapped) d_dist_.reserve(n);
    S* distances = how.mapped ? h_dist_.device_data() : d_dist_.data();
    profile_.operations += how.rows ? model_.launch_rows_distances(poses, call.n_frames, distances, stream_.get())
                                    : model_.launch_distances(poses, call.n_frames, distances, stream_.get());
    enqueue_download(h_dist_, d_dist_, n, how.mapped);
  }
}

template <class S>
void CudaEvaluator<S>::complete_full(const PendingCall& call, std::vector<DistanceResult<double>>& out) {
  wait();
  const auto t1 = Clock::now();
  const std::size_t n = static_cast<std::size_t>(call.n_frames) * model_.n_pairs();
  out.resize(n);
  if constexpr (std::is_same_v<S, double>) {
    if (n > 0) std::memcpy(out.data(), h_full_.data(), n * sizeof(DistanceResult<double>));
  } else {
    for (std::size_t i = 0; i < n; ++i) out[i] = to_double(h_full_.data()[i]);
  }
  profile_.finish_us = us_between(t1, Clock::now());
}

template <class S>
void CudaEvaluator<S>::complete_distances(const PendingCall& call, std::vector<double>& out) {
  wait();
  const auto t1 = Clock::now();
  const std::size_t n = static_cast<std::size_t>(call.n_frames) * model_.n_pairs();
  out.assign(h_dist_.data(), h_dist_.data() + n);
  profile_.finish_us = us_between(t1, Clock::now());
}

template <class S>
void CudaEvaluator<S>::evaluate(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                                std::vector<DistanceResult<double>>& out) {
  check_idle("evaluate");
  begin_evaluate(X_W_bodies, n_frames, ResultMode::kFull);
  finish(out);
}

template <class S>
void CudaEvaluator<S>::evaluate_distances(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                                          std::vector<double>& out) {
  check_idle("evaluate_distances");
  begin_evaluate(X_W_bodies, n_frames, ResultMode::kDistances);
  finish(out);
}

template <class S>
void CudaEvaluator<S>::evaluate_min_per_frame(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                                              std::vector<FrameMinimum>& out) {
  check_idle("evaluate_min_per_frame");
  detail::check_pose_count(X_W_bodies.size(), n_frames, model_.n_bodies());  // before profile_ changes
  const Resolved how = resolve(n_frames, false);  // the per-group kernels' reduction
  const std::size_t n = static_cast<std::size_t>(n_frames) * model_.n_groups();
  try {
    profile_ = {CallKernels::kPerGroup, how.mapped ? CallIo::kMapped : CallIo::kCopy};
    const Pose<S>* poses = upload(X_W_bodies, how.mapped);
    h_min_.reserve(n);
    if (!how.mapped) d_min_.reserve(n);
    detail::MinCandidate<S>* minima = how.mapped ? h_min_.device_data() : d_min_.data();
    profile_.operations += model_.launch_min_per_frame(poses, n_frames, minima, stream_.get());
    enqueue_download(h_min_, d_min_, n, how.mapped);
  } catch (...) {
    drain_stream();
    throw;
  }
  wait();
  const auto t1 = Clock::now();
  merge_group_minima(h_min_.data(), model_.n_groups(), n_frames, out);
  profile_.finish_us = us_between(t1, Clock::now());
}

template class CudaEvaluator<float>;
template class CudaEvaluator<double>;

namespace {
constexpr std::pair<const char*, CallKernels> kKernelNames[] = {
    {"auto", CallKernels::kAuto}, {"per-group", CallKernels::kPerGroup}, {"frame-rows", CallKernels::kFrameRows}};
constexpr std::pair<const char*, CallIo> kIoNames[] = {
    {"auto", CallIo::kAuto}, {"copy", CallIo::kCopy}, {"mapped", CallIo::kMapped}};
}  // namespace

CallPlan parse_call_plan(const std::string& name) {
  const std::size_t slash = name.find('/');
  const std::string kernels = name.substr(0, slash);
  const std::string io = slash == std::string::npos ? "auto" : name.substr(slash + 1);
  CallPlan plan;
  bool kernels_ok = false, io_ok = false;
  for (const auto& [word, k] : kKernelNames)
    if (kernels == word) plan.kernels = k, kernels_ok = true;
  for (const auto& [word, i] : kIoNames)
    if (io == word) plan.io = i, io_ok = true;
  if (!kernels_ok || !io_ok)
    throw std::invalid_argument("CUDA call plan '" + name +
                                "': expected KERNELS/IO with KERNELS auto, per-group or frame-rows and IO auto, copy "
                                "or mapped (\"auto\" alone: auto/auto)");
  return plan;
}

std::string call_plan_name(const CallPlan& plan) {
  std::string out;
  for (const auto& [word, k] : kKernelNames)
    if (plan.kernels == k) out = word;
  for (const auto& [word, i] : kIoNames)
    if (plan.io == i) out += std::string("/") + word;
  return out;
}

CallPlan default_call_plan() {
  const char* env = std::getenv("TRAJLUT_CUDA_CALL");
  if (env == nullptr || *env == '\0') return kVerifiedCallPlan;
  try {
    return parse_call_plan(env);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("TRAJLUT_CUDA_CALL: ") + e.what());
  }
}

}  // namespace cuda

std::unique_ptr<BatchEvaluator> make_cuda_evaluator(const CollisionModel& model, Precision precision) {
  const cuda::CallPlan plan = cuda::default_call_plan();
  if (precision == Precision::kFloat) return std::make_unique<cuda::CudaEvaluator<float>>(model, plan);
  return std::make_unique<cuda::CudaEvaluator<double>>(model, plan);
}

}  // namespace trajlut::collision
