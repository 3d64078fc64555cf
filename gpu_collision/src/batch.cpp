// Host API entry points: backend choice, whether a GPU can be used, and the
// two-phase call's state checks (BatchEvaluator::begin_evaluate / finish).
#include <atomic>
#include <stdexcept>
#include <string>

#include "batch_impl.h"
#if defined(TRAJLUT_HAVE_CUDA)
#include "trajlut/gpu_collision/cuda_support.h"
#endif

namespace trajlut::collision {

bool cuda_available() {
#if defined(TRAJLUT_HAVE_CUDA)
  return cuda::usable_device_count() > 0;
#else
  return false;
#endif
}

int cuda_device_count() {
#if defined(TRAJLUT_HAVE_CUDA)
  return cuda::usable_device_count();
#else
  return 0;
#endif
}

void set_cuda_device(int device) {
#if defined(TRAJLUT_HAVE_CUDA)
  const int count = cuda::usable_device_count();
  if (device < 0 || device >= count) {
    throw std::runtime_error("CUDA device " + std::to_string(device) + " requested, but " +
                             std::to_string(count) + " usable device(s) are present" +
                             (count > 0 ? " (valid: 0.." + std::to_string(count - 1) + ")" : ""));
  }
  TRAJLUT_CUDA_CHECK(cudaSetDevice(device));
#else
  throw std::runtime_error("CUDA device " + std::to_string(device) +
                           " requested, but this trajlut build has no CUDA path (configured without nvcc)");
#endif
}

std::string cuda_device_name() {
#if defined(TRAJLUT_HAVE_CUDA)
  return cuda::device_properties(cuda::init_device()).name;
#else
  throw std::runtime_error("cuda_device_name(): this trajlut build has no CUDA path (configured without nvcc)");
#endif
}

namespace {
const char* mode_name(ResultMode mode) {
  switch (mode) {
    case ResultMode::kFull: return "ResultMode::kFull";
    case ResultMode::kDistances: return "ResultMode::kDistances";
    case ResultMode::kSoftminRows: return "ResultMode::kSoftminRows";
  }
  return "ResultMode::?";
}
}  // namespace

void BatchEvaluator::check_idle(const char* what) const {
  if (pending_)
    throw std::logic_error(std::string("BatchEvaluator::") + what + ": a two-phase call (begin_evaluate, " +
                           mode_name(call_.mode) + ") is pending; finish() it first");
}

void BatchEvaluator::begin_evaluate(const std::vector<Pose<double>>& X_WB, int n_frames, ResultMode mode) {
  check_idle("begin_evaluate");
  if (mode == ResultMode::kSoftminRows)
    throw std::logic_error("BatchEvaluator::begin_evaluate: soft-min rows are begun with begin_softmin_rows");
  const PendingCall call{&X_WB, n_frames, mode, {}};
  start(call);  // throws to refuse the call: nothing pending then
  call_ = call;
  pending_ = true;
}

// Ends the pending call, which must be of `mode` (`type` names finish's
// output for the message); the call is over before the hook runs (it may
// throw, and the defaults call evaluate*(), which must not see a pending call).
void BatchEvaluator::end_pending(ResultMode mode, const char* type) {
  if (!pending_) throw std::logic_error("BatchEvaluator::finish: no call pending (begin first)");
  if (call_.mode != mode)
    throw std::logic_error(std::string("BatchEvaluator::finish: the pending call is ") + mode_name(call_.mode) +
                           "; finish it into its own output type, not " + type);
  pending_ = false;
}

void BatchEvaluator::finish(std::vector<DistanceResult<double>>& out) {
  end_pending(ResultMode::kFull, "DistanceResults");
  complete_full(call_, out);
}

void BatchEvaluator::finish(std::vector<double>& out) {
  end_pending(ResultMode::kDistances, "distances");
  complete_distances(call_, out);
}

int BatchEvaluator::set_softmin_rows(const SoftminRowSpec& spec) {
  check_idle("set_softmin_rows");
  if (!supports_softmin_rows())
    throw std::logic_error("BatchEvaluator::set_softmin_rows: this backend computes no soft-min rows "
                           "(supports_softmin_rows() is false: the CUDA backend in double does)");
  static std::atomic<int> next_id{1};  // ids unique across evaluators too
  softmin_rows_id_ = 0;                // none while the new description is being kept
  keep_softmin_rows(spec);
  softmin_rows_id_ = next_id++;
  return softmin_rows_id_;
}

void BatchEvaluator::begin_softmin_rows(const std::vector<Pose<double>>& X_WB, int n_frames,
                                        const SoftminRowInputs& inputs) {
  check_idle("begin_softmin_rows");
  if (!supports_softmin_rows())
    throw std::logic_error("BatchEvaluator::begin_softmin_rows: this backend computes no soft-min rows "
                           "(supports_softmin_rows() is false)");
  if (softmin_rows_id_ == 0)
    throw std::logic_error("BatchEvaluator::begin_softmin_rows: no rows set (set_softmin_rows first)");
  if (inputs.rows_id != softmin_rows_id_)
    throw std::logic_error("BatchEvaluator::begin_softmin_rows: the inputs are for rows " +
                           std::to_string(inputs.rows_id) + ", this evaluator holds rows " +
                           std::to_string(softmin_rows_id_) +
                           " (another problem set its rows here since: one problem with device rows per evaluator)");
  const PendingCall call{&X_WB, n_frames, ResultMode::kSoftminRows, inputs};
  start(call);
  call_ = call;
  pending_ = true;
}

void BatchEvaluator::finish(SoftminRows& out) {
  end_pending(ResultMode::kSoftminRows, "SoftminRows");
  complete_softmin_rows(call_, out);
}

void BatchEvaluator::keep_softmin_rows(const SoftminRowSpec&) {
  throw std::logic_error("BatchEvaluator::set_softmin_rows: supports_softmin_rows() without keep_softmin_rows");
}

void BatchEvaluator::complete_softmin_rows(const PendingCall&, SoftminRows&) {
  throw std::logic_error("BatchEvaluator::finish(SoftminRows&): supports_softmin_rows() without complete_softmin_rows");
}

void BatchEvaluator::start(const PendingCall&) {}

void BatchEvaluator::complete_full(const PendingCall& call, std::vector<DistanceResult<double>>& out) {
  evaluate(*call.X_WB, call.n_frames, out);
}

void BatchEvaluator::complete_distances(const PendingCall& call, std::vector<double>& out) {
  evaluate_distances(*call.X_WB, call.n_frames, out);
}

std::unique_ptr<BatchEvaluator> make_evaluator(const CollisionModel& model, Backend backend,
                                               Precision precision) {
  return make_evaluator(model, backend, precision, EvaluatorOptions{});
}

std::unique_ptr<BatchEvaluator> make_evaluator(const CollisionModel& model, Backend backend, Precision precision,
                                               const EvaluatorOptions& options) {
  switch (backend) {
    case Backend::kCpu:
      return make_cpu_evaluator(model, precision, options);
    case Backend::kCuda:
#if defined(TRAJLUT_HAVE_CUDA)
      return make_cuda_evaluator(model, precision);
#else
      throw std::runtime_error(
          "make_evaluator(kCuda): this trajlut build has no CUDA path (configured without nvcc); "
          "use Backend::kCpu explicitly");
#endif
  }
  throw std::invalid_argument("make_evaluator: unknown backend");
}

}  // namespace trajlut::collision
