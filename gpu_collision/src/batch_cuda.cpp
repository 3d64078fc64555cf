// CUDA backend of BatchEvaluator: a resident DeviceModel, one stream, and
// pinned host / device buffers that grow on demand and are reused.
// begin_evaluate (start) queues a whole call and finish (complete_*) waits
// for it, so the caller may work in between; evaluate() is the two back to
// back.  A call of the auto plan on the planner's sizes is one kernel and
// one synchronize: the kernel reads the poses from and writes the results to
// pinned host memory (batch_cuda.h, CallPlan); the soft-min rows call's two
// kernels go as one captured graph.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "batch_impl.h"
#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision {
namespace cuda {
namespace {

double us_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// Copies n doubles into pinned memory that the GPU reads next, with
// non-temporal (streaming) stores where the CPU has them.  Why: a plain store
// to a line that is not in the cache first reads the line (read for
// ownership), and between two calls the caller's own work (the solver)
// evicts the buffer's lines, so plain stores wait on memory line after line;
// streaming stores write whole lines without reading them, and nothing on
// the CPU reads these buffers back.  Same bits as memcpy.  The stores are
// weakly ordered: store_fence() must follow before the work is launched.
void stream_doubles(double* dst, const double* src, std::size_t n) {
#if defined(__x86_64__)
  for (std::size_t i = 0; i < n; ++i) {
    long long bits;
    std::memcpy(&bits, src + i, sizeof bits);
    _mm_stream_si64(reinterpret_cast<long long*>(dst + i), bits);
  }
#else
  std::memcpy(dst, src, n * sizeof(double));
#endif
}

// Orders the streaming stores before what follows (the launch's doorbell).
void store_fence() {
#if defined(__x86_64__)
  _mm_sfence();
#endif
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

// Casts the poses (to S; in double streamed, see stream_doubles) into the
// pinned buffer and, unless the kernels read them there in place, copies
// them to the device on the stream.  Returns the poses' address for the
// kernels.  The caller has checked the pose count.
template <class S>
const Pose<S>* CudaEvaluator<S>::upload(const std::vector<Pose<double>>& X_WB, bool mapped) {
  const auto t0 = Clock::now();
  call_profiled_ = profiling_;
  TRAJLUT_CUDA_CHECK(cudaSetDevice(device_));  // the calling thread may not be the constructing one
  profile_.select_us = us_between(t0, Clock::now());
  const std::size_t n = X_WB.size();
  h_poses_.reserve(n);
  if constexpr (std::is_same_v<S, double>) {
    static_assert(sizeof(Pose<double>) == 12 * sizeof(double), "a pose is its 12 doubles (R row-major, then p)");
    stream_doubles(reinterpret_cast<double*>(h_poses_.data()), reinterpret_cast<const double*>(X_WB.data()),
                   12 * n);
  } else {
    for (std::size_t i = 0; i < n; ++i) h_poses_.data()[i] = cast_pose<S>(X_WB[i]);
  }
  store_fence();  // these stores, and the soft-min rows' inputs streamed before them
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
  detail::check_pose_count(call.X_WB->size(), call.n_frames, model_.n_bodies());  // before profile_ changes
  try {
    enqueue(call);
  } catch (...) {
    drain_stream();
    throw;
  }
}

template <class S>
void CudaEvaluator<S>::enqueue(const PendingCall& call) {
  if (call.mode == ResultMode::kSoftminRows) return enqueue_softmin_rows(call);
  const Resolved how = resolve(call.n_frames, true);
  profile_ = {how.rows ? CallKernels::kFrameRows : CallKernels::kPerGroup, how.mapped ? CallIo::kMapped : CallIo::kCopy};
  const Pose<S>* poses = upload(*call.X_WB, how.mapped);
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

namespace {

// Copies a host table into a device buffer (synchronously: set once per problem).
template <class T>
void upload_table(const std::vector<T>& host, DeviceBuffer<T>& device) {
  device.reserve(std::max<std::size_t>(host.size(), 1));
  if (!host.empty())
    TRAJLUT_CUDA_CHECK(cudaMemcpy(device.data(), host.data(), host.size() * sizeof(T), cudaMemcpyHostToDevice));
}

void check_softmin_spec(const SoftminRowSpec& s, int n_pairs) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("set_softmin_rows: " + what);
  };
  if (s.n_pairs != n_pairs)
    fail("n_pairs " + std::to_string(s.n_pairs) + " differs from the model's " + std::to_string(n_pairs));
  if (s.n_frames < 2) fail("n_frames must be >= 2 (got " + std::to_string(s.n_frames) + ")");
  if (s.njp <= 0) fail("njp must be > 0");
  if (s.n_points < 3) fail("n_points must be >= 3 (two fixed control points and a free one)");
  if (!(s.beta > 0)) fail("beta must be > 0");
  if (s.row_pair.empty()) fail("no rows");
  if (s.row_via_end.size() != s.row_pair.size()) fail("row_via_end needs one entry per row");
  for (std::size_t c = 0; c < s.row_pair.size(); ++c) {
    if (s.row_pair[c] < 0 || s.row_pair[c] >= n_pairs) fail("row " + std::to_string(c) + ": pair out of range");
    if (s.row_via_end[c] < 1 || s.row_via_end[c] > s.n_frames) fail("row " + std::to_string(c) + ": via end out of range");
  }
  const std::size_t sides = 2 * static_cast<std::size_t>(n_pairs);
  if (s.side.size() != sides || s.side_body.size() != sides) fail("side and side_body need 2 * n_pairs entries");
  const std::size_t n_bodies = s.moves.size() / static_cast<std::size_t>(s.njp);
  if (s.moves.size() % static_cast<std::size_t>(s.njp) != 0) fail("moves must hold whole rows of njp lanes");
  for (std::size_t i = 0; i < sides; ++i)
    if (s.side[i] == RowSide::kArm && (s.side_body[i] < 0 || static_cast<std::size_t>(s.side_body[i]) >= n_bodies))
      fail("an arm side's body has no row in moves");
  if (s.revolute.size() != static_cast<std::size_t>(s.njp)) fail("revolute needs njp lanes");
  const std::size_t nv = static_cast<std::size_t>(s.n_frames);
  if (s.N.size() != nv * s.n_points) fail("N needs n_frames * n_points values");
  if (s.basis_lo.size() != nv || s.basis_hi.size() != nv || s.s_via.size() != nv)
    fail("basis_lo, basis_hi and s_via need n_frames entries");
}

}  // namespace

template <class S>
void CudaEvaluator<S>::keep_softmin_rows(const SoftminRowSpec& spec) {
  if constexpr (!std::is_same_v<S, double>) {
    throw std::logic_error("set_softmin_rows: the CUDA backend computes soft-min rows in double only");
  } else {
    check_softmin_spec(spec, model_.n_pairs());
    TRAJLUT_CUDA_CHECK(cudaSetDevice(device_));
    upload_table(spec.row_pair, rows_.row_pair);
    upload_table(spec.row_via_end, rows_.row_via_end);
    upload_table(spec.side, rows_.side);
    upload_table(spec.side_body, rows_.side_body);
    upload_table(spec.moves, rows_.moves);
    upload_table(spec.revolute, rows_.revolute);
    upload_table(spec.N, rows_.N);
    upload_table(spec.basis_lo, rows_.basis_lo);
    upload_table(spec.basis_hi, rows_.basis_hi);
    upload_table(spec.s_via, rows_.s_via);
    rows_.spec = spec;
  }
}

// Full results into device memory (the frame-row or per-group kernels, as
// the plan resolves), the inputs copied up, then the rows kernel writing the
// rows into the pinned buffer (in place when the device maps host memory).
template <class S>
void CudaEvaluator<S>::enqueue_softmin_rows(const PendingCall& call) {
  if constexpr (!std::is_same_v<S, double>) {
    throw std::logic_error("begin_softmin_rows: the CUDA backend computes soft-min rows in double only");
  } else {
    // BatchEvaluator::begin_softmin_rows refused the call unless rows_ holds the inputs' rows.
    const SoftminRowSpec& spec = rows_.spec;
    if (call.n_frames != spec.n_frames)
      throw std::invalid_argument("begin_softmin_rows: " + std::to_string(call.n_frames) +
                                  " frames, the rows were set for " + std::to_string(spec.n_frames));
    const bool target = spec.has_target_sides();
    if (call.rows.axis == nullptr || call.rows.origin == nullptr || (target && call.rows.target == nullptr))
      throw std::invalid_argument("begin_softmin_rows: missing inputs (axis, origin, and target for target sides)");
    const Resolved how = resolve(call.n_frames, true);
    const bool map_rows = can_map_ && plan_.io != CallIo::kCopy;
    profile_ = {how.rows ? CallKernels::kFrameRows : CallKernels::kPerGroup, map_rows ? CallIo::kMapped : CallIo::kCopy};
    // Inputs first into the pinned buffer frame by frame (streamed host writes, before anything is queued).
    const int per_frame = softmin_row_inputs_per_frame(spec);
    const std::size_t lanes = 3 * static_cast<std::size_t>(spec.njp);
    const std::size_t n_in = static_cast<std::size_t>(spec.n_frames) * per_frame;
    h_rows_in_.reserve(n_in);
    d_rows_in_.reserve(n_in);
    for (int k = 0; k < spec.n_frames; ++k) {
      double* dst = h_rows_in_.data() + static_cast<std::size_t>(k) * per_frame;
      stream_doubles(dst, call.rows.axis + k * lanes, lanes);
      stream_doubles(dst + lanes, call.rows.origin + k * lanes, lanes);
      if (target) stream_doubles(dst + 2 * lanes, call.rows.target + static_cast<std::size_t>(k) * 9, 9);
    }  // upload's store_fence() orders these too
    const Pose<S>* poses = upload(*call.X_WB, how.mapped);
    const std::size_t n = static_cast<std::size_t>(call.n_frames) * model_.n_pairs();
    d_full_.reserve(n);
    const std::size_t n_out = softmin_rows_size(spec);
    h_rows_out_.reserve(n_out);
    if (!map_rows) d_rows_out_.reserve(n_out);
    double* rows_out = map_rows ? h_rows_out_.device_data() : d_rows_out_.data();
    const SoftminRowArgs args{static_cast<int>(spec.row_pair.size()), spec.n_frames, spec.n_pairs, spec.njp,
                              spec.n_points, per_frame, spec.beta, rows_.row_pair.data(), rows_.row_via_end.data(),
                              rows_.side.data(), rows_.side_body.data(), rows_.moves.data(), rows_.revolute.data(),
                              rows_.N.data(), rows_.basis_lo.data(), rows_.basis_hi.data(), rows_.s_via.data()};
    // With the frame-row kernel reading host memory in place, the inputs ride
    // along with the poses; otherwise one copy up.
    const bool ride = how.rows && how.mapped;
    const FrameCopy<S> copy{h_rows_in_.device_data(), d_rows_in_.data(), per_frame};
    const auto both_kernels = [&](cudaStream_t stream) {
      model_.launch_rows_full(poses, call.n_frames, d_full_.data(), stream, copy);
      launch_softmin_rows(args, d_full_.data(), d_rows_in_.data(), rows_out, stream);
    };
    if (ride && map_rows && plan_.launch == CallLaunch::kAuto) {
      // Nothing else goes on the stream: the two kernels as one graph.
      const RowsGraphKey key{call.rows.rows_id, call.n_frames, poses, d_full_.data(), copy.src, copy.dst, rows_out};
      if (rows_graph_.empty() || !(key == rows_graph_key_)) {
        rows_graph_key_ = {};
        try {
          rows_graph_.capture(stream_.get(), both_kernels);
        } catch (const std::runtime_error& e) {
          throw std::runtime_error(std::string("capturing the soft-min rows call as a CUDA graph: ") + e.what() +
                                   " (TRAJLUT_CUDA_CALL=auto/auto/stream launches its kernels on the stream instead)");
        }
        rows_graph_key_ = key;
        profile_.captured = true;
      }
      rows_graph_.launch(stream_.get());
      profile_.graph = true;
      ++profile_.operations;
    } else if (ride) {
      both_kernels(stream_.get());
      profile_.operations += 2;
    } else {
      profile_.operations += how.rows ? model_.launch_rows_full(poses, call.n_frames, d_full_.data(), stream_.get())
                                      : model_.launch_full(poses, call.n_frames, d_full_.data(), stream_.get());
      TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(d_rows_in_.data(), h_rows_in_.data(), n_in * sizeof(double),
                                         cudaMemcpyHostToDevice, stream_.get()));
      launch_softmin_rows(args, d_full_.data(), d_rows_in_.data(), rows_out, stream_.get());
      profile_.operations += 2;
    }
    profile_.bytes_up += n_in * sizeof(double);
    enqueue_download(h_rows_out_, d_rows_out_, n_out, map_rows);
  }
}

template <class S>
void CudaEvaluator<S>::complete_softmin_rows(const PendingCall&, SoftminRows& out) {
  wait();
  const auto t1 = Clock::now();
  const std::size_t n = softmin_rows_size(rows_.spec);
  out.data.assign(h_rows_out_.data(), h_rows_out_.data() + n);
  profile_.finish_us = us_between(t1, Clock::now());
}

template <class S>
void CudaEvaluator<S>::evaluate(const std::vector<Pose<double>>& X_WB, int n_frames,
                                std::vector<DistanceResult<double>>& out) {
  check_idle("evaluate");
  begin_evaluate(X_WB, n_frames, ResultMode::kFull);
  finish(out);
}

template <class S>
void CudaEvaluator<S>::evaluate_distances(const std::vector<Pose<double>>& X_WB, int n_frames,
                                          std::vector<double>& out) {
  check_idle("evaluate_distances");
  begin_evaluate(X_WB, n_frames, ResultMode::kDistances);
  finish(out);
}

template <class S>
void CudaEvaluator<S>::evaluate_min_per_frame(const std::vector<Pose<double>>& X_WB, int n_frames,
                                              std::vector<FrameMinimum>& out) {
  check_idle("evaluate_min_per_frame");
  detail::check_pose_count(X_WB.size(), n_frames, model_.n_bodies());  // before profile_ changes
  const Resolved how = resolve(n_frames, false);  // the per-group kernels' reduction
  const std::size_t n = static_cast<std::size_t>(n_frames) * model_.n_groups();
  try {
    profile_ = {CallKernels::kPerGroup, how.mapped ? CallIo::kMapped : CallIo::kCopy};
    const Pose<S>* poses = upload(X_WB, how.mapped);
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
constexpr std::pair<const char*, CallLaunch> kLaunchNames[] = {{"auto", CallLaunch::kAuto},
                                                               {"stream", CallLaunch::kStream}};
}  // namespace

CallPlan parse_call_plan(const std::string& name) {
  const std::size_t slash = name.find('/');
  const std::size_t slash2 = slash == std::string::npos ? std::string::npos : name.find('/', slash + 1);
  const std::string kernels = name.substr(0, slash);
  const std::string io = slash == std::string::npos ? "auto" : name.substr(slash + 1, slash2 - slash - 1);
  const std::string launch = slash2 == std::string::npos ? "auto" : name.substr(slash2 + 1);
  CallPlan plan;
  bool kernels_ok = false, io_ok = false, launch_ok = false;
  for (const auto& [word, k] : kKernelNames)
    if (kernels == word) plan.kernels = k, kernels_ok = true;
  for (const auto& [word, i] : kIoNames)
    if (io == word) plan.io = i, io_ok = true;
  for (const auto& [word, l] : kLaunchNames)
    if (launch == word) plan.launch = l, launch_ok = true;
  if (!kernels_ok || !io_ok || !launch_ok)
    throw std::invalid_argument("CUDA call plan '" + name +
                                "': expected KERNELS/IO[/LAUNCH] with KERNELS auto, per-group or frame-rows, IO auto, "
                                "copy or mapped, and LAUNCH auto or stream (\"auto\" alone: auto/auto)");
  return plan;
}

std::string call_plan_name(const CallPlan& plan) {
  std::string out;
  for (const auto& [word, k] : kKernelNames)
    if (plan.kernels == k) out = word;
  for (const auto& [word, i] : kIoNames)
    if (plan.io == i) out += std::string("/") + word;
  if (plan.launch != CallLaunch::kAuto)
    for (const auto& [word, l] : kLaunchNames)
      if (plan.launch == l) out += std::string("/") + word;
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
