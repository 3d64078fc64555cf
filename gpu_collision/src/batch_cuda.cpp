// CUDA backend of BatchEvaluator: a resident DeviceModel, one stream, and
// pinned host / device buffers that grow on demand and are reused.
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "batch_impl.h"
#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision {
namespace {

template <class S>
class CudaEvaluator final : public BatchEvaluator {
 public:
  explicit CudaEvaluator(const CollisionModel& model) : model_(model) { TRAJLUT_CUDA_CHECK(cudaGetDevice(&device_)); }

  void evaluate(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                std::vector<DistanceResult<double>>& out) override {
    const std::size_t n = upload(X_W_bodies, n_frames) * model_.n_pairs();
    d_full_.reserve(n);
    h_full_.reserve(n);
    model_.launch_full(d_poses_.data(), n_frames, d_full_.data(), stream_.get());
    download(h_full_, d_full_, n);
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = to_double(h_full_.data()[i]);
  }

  void evaluate_distances(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                          std::vector<double>& out) override {
    const std::size_t n = upload(X_W_bodies, n_frames) * model_.n_pairs();
    d_dist_.reserve(n);
    h_dist_.reserve(n);
    model_.launch_distances(d_poses_.data(), n_frames, d_dist_.data(), stream_.get());
    download(h_dist_, d_dist_, n);
    out.assign(h_dist_.data(), h_dist_.data() + n);
  }

  void evaluate_min_per_frame(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                              std::vector<FrameMinimum>& out) override {
    const std::size_t n = upload(X_W_bodies, n_frames) * model_.n_groups();
    d_min_.reserve(n);
    h_min_.reserve(n);
    model_.launch_min_per_frame(d_poses_.data(), n_frames, d_min_.data(), stream_.get());
    download(h_min_, d_min_, n);
    cuda::merge_group_minima(h_min_.data(), model_.n_groups(), n_frames, out);
  }

  int n_pairs() const override { return model_.n_pairs(); }
  Backend backend() const override { return Backend::kCuda; }
  Precision precision() const override { return std::is_same_v<S, float> ? Precision::kFloat : Precision::kDouble; }
  std::string device_name() const override { return cuda::device_properties(device_).name; }

 private:
  // Copies the poses (in S) to the device on the stream; returns n_frames.
  std::size_t upload(const std::vector<Pose<double>>& X_W_bodies, int n_frames) {
    detail::check_pose_count(X_W_bodies.size(), n_frames, model_.n_bodies());
    TRAJLUT_CUDA_CHECK(cudaSetDevice(device_));  // the calling thread may not be the constructing one
    const std::size_t n = X_W_bodies.size();
    h_poses_.reserve(n);
    d_poses_.reserve(n);
    for (std::size_t i = 0; i < n; ++i) h_poses_.data()[i] = cast_pose<S>(X_W_bodies[i]);
    if (n > 0)
      TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(d_poses_.data(), h_poses_.data(), n * sizeof(Pose<S>),
                                         cudaMemcpyHostToDevice, stream_.get()));
    return static_cast<std::size_t>(n_frames);
  }

  template <class T>
  void download(cuda::PinnedBuffer<T>& host, const cuda::DeviceBuffer<T>& device, std::size_t n) {
    if (n > 0)
      TRAJLUT_CUDA_CHECK(
          cudaMemcpyAsync(host.data(), device.data(), n * sizeof(T), cudaMemcpyDeviceToHost, stream_.get()));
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
};

}  // namespace

std::unique_ptr<BatchEvaluator> make_cuda_evaluator(const CollisionModel& model, Precision precision) {
  if (precision == Precision::kFloat) return std::make_unique<CudaEvaluator<float>>(model);
  return std::make_unique<CudaEvaluator<double>>(model);
}

}  // namespace trajlut::collision
