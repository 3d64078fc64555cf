// CUDA backend of BatchEvaluator: a resident DeviceModel, one stream,
// pinned host / device buffers that grow on demand and are reused, and each
// mode's repeated call replayed as a CUDA graph.
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "batch_impl.h"
#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision {
namespace {

// What one call enqueues depends on its mode, frame count and buffer
// addresses (a grown buffer moves): calls with equal keys enqueue the same
// copies and kernels with the same arguments.
struct CallKey {
  int n_frames = -1;
  const void* h_in = nullptr;
  const void* d_in = nullptr;
  const void* d_out = nullptr;
  const void* h_out = nullptr;
  std::pair<const void*, const void*> scratch{};
  bool operator==(const CallKey& o) const {
    return n_frames == o.n_frames && h_in == o.h_in && d_in == o.d_in && d_out == o.d_out && h_out == o.h_out &&
           scratch == o.scratch;
  }
};

// A call sequence replayed as a CUDA graph.  The planner evaluates the same
// via-point grid thousands of times per cell; at 30 frames each of the ~10
// kernels of a call (one per pair group, two for box groups) runs for a few
// microseconds, so per-launch overhead and the gaps between kernels were most
// of the call.  The first call of a key runs directly (buffers grow there),
// the second records the graph, later ones replay it: one launch per call.
struct RecordedCall {
  CallKey seen;      // the last call run directly
  CallKey recorded;  // what `graph` holds
  cuda::GraphExec graph;
};

template <class S>
class CudaEvaluator final : public BatchEvaluator {
 public:
  explicit CudaEvaluator(const CollisionModel& model) : model_(model) { TRAJLUT_CUDA_CHECK(cudaGetDevice(&device_)); }

  void evaluate(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                std::vector<DistanceResult<double>>& out) override {
    const std::size_t n = stage_poses(X_W_bodies, n_frames) * model_.n_pairs();
    d_full_.reserve(n);
    h_full_.reserve(n);
    run(full_, n_frames, n, h_full_, d_full_,
        [&] { model_.launch_full(d_poses_.data(), n_frames, d_full_.data(), stream_.get()); });
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = to_double(h_full_.data()[i]);
  }

  void evaluate_distances(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                          std::vector<double>& out) override {
    const std::size_t n = stage_poses(X_W_bodies, n_frames) * model_.n_pairs();
    d_dist_.reserve(n);
    h_dist_.reserve(n);
    run(distances_, n_frames, n, h_dist_, d_dist_,
        [&] { model_.launch_distances(d_poses_.data(), n_frames, d_dist_.data(), stream_.get()); });
    out.assign(h_dist_.data(), h_dist_.data() + n);
  }

  void evaluate_min_per_frame(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                              std::vector<FrameMinimum>& out) override {
    const std::size_t n = stage_poses(X_W_bodies, n_frames) * model_.n_groups();
    d_min_.reserve(n);
    h_min_.reserve(n);
    run(minima_, n_frames, n, h_min_, d_min_,
        [&] { model_.launch_min_per_frame(d_poses_.data(), n_frames, d_min_.data(), stream_.get()); });
    cuda::merge_group_minima(h_min_.data(), model_.n_groups(), n_frames, out);
  }

  int n_pairs() const override { return model_.n_pairs(); }
  Backend backend() const override { return Backend::kCuda; }
  Precision precision() const override { return std::is_same_v<S, float> ? Precision::kFloat : Precision::kDouble; }
  std::string device_name() const override { return cuda::device_properties(device_).name; }

 private:
  // The poses in S into the pinned staging buffer; returns n_frames.
  std::size_t stage_poses(const std::vector<Pose<double>>& X_W_bodies, int n_frames) {
    detail::check_pose_count(X_W_bodies.size(), n_frames, model_.n_bodies());
    TRAJLUT_CUDA_CHECK(cudaSetDevice(device_));  // the calling thread may not be the constructing one
    const std::size_t n = X_W_bodies.size();
    h_poses_.reserve(n);
    d_poses_.reserve(n);
    for (std::size_t i = 0; i < n; ++i) h_poses_.data()[i] = cast_pose<S>(X_W_bodies[i]);
    return static_cast<std::size_t>(n_frames);
  }

  // Poses up, `launch`, n_out results down, then waits: directly, or as the
  // call's recorded graph (RecordedCall).
  template <class T, class Launch>
  void run(RecordedCall& call, int n_frames, std::size_t n_out, cuda::PinnedBuffer<T>& host,
           const cuda::DeviceBuffer<T>& device, const Launch& launch) {
    const std::size_t n_in = static_cast<std::size_t>(n_frames) * model_.n_bodies();
    const auto enqueue = [&] {
      if (n_in > 0)
        TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(d_poses_.data(), h_poses_.data(), n_in * sizeof(Pose<S>),
                                           cudaMemcpyHostToDevice, stream_.get()));
      launch();
      if (n_out > 0)
        TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(host.data(), device.data(), n_out * sizeof(T), cudaMemcpyDeviceToHost,
                                           stream_.get()));
    };
    const auto key = [&] {
      return CallKey{n_frames, h_poses_.data(), d_poses_.data(), device.data(), host.data(),
                     model_.scratch_addresses()};
    };
    const CallKey now = key();
    if (n_out == 0) {
      enqueue();
    } else if (!call.graph.empty() && call.recorded == now) {
      call.graph.replay(stream_.get());
    } else if (call.seen == now) {
      call.graph.record(stream_.get(), enqueue);
      call.recorded = key();  // as recorded (equal to `now` unless recording moved a buffer)
      call.graph.replay(stream_.get());
    } else {
      enqueue();
      call.seen = key();  // after the launch, which may have grown the model's scratch
    }
    stream_.synchronize();
  }

  const cuda::DeviceModel<S> model_;  // first: throws before anything else is allocated when no GPU
  int device_ = 0;
  const cuda::Stream stream_;
  cuda::PinnedBuffer<Pose<S>> h_poses_;
  cuda::DeviceBuffer<Pose<S>> d_poses_;
  cuda::PinnedBuffer<DistanceResult<S>> h_full_;
  cuda::DeviceBuffer<DistanceResult<S>> d_full_;
  cuda::PinnedBuffer<S> h_dist_;
  cuda::DeviceBuffer<S> d_dist_;
  cuda::PinnedBuffer<detail::MinCandidate<S>> h_min_;
  cuda::DeviceBuffer<detail::MinCandidate<S>> d_min_;
  RecordedCall full_, distances_, minima_;
};

}  // namespace

std::unique_ptr<BatchEvaluator> make_cuda_evaluator(const CollisionModel& model, Precision precision) {
  if (precision == Precision::kFloat) return std::make_unique<CudaEvaluator<float>>(model);
  return std::make_unique<CudaEvaluator<double>>(model);
}

}  // namespace trajlut::collision
