#pragma once
// CUDA plumbing for the collision batch: error checks that throw, device
// initialization, and RAII device/pinned buffers, streams, events and
// captured graphs.
// Only available when TRAJLUT_HAVE_CUDA is defined.
#include <cuda_runtime_api.h>

#include <cstddef>
#include <utility>

namespace trajlut::collision::cuda {

// Throws std::runtime_error("FILE:LINE: EXPR: cudaGetErrorString(e)").
[[noreturn]] void throw_cuda_error(cudaError_t e, const char* expr, const char* file, int line);

#define TRAJLUT_CUDA_CHECK(expr)                                                               \
  do {                                                                                         \
    const cudaError_t trajlut_cuda_err_ = (expr);                                              \
    if (trajlut_cuda_err_ != cudaSuccess)                                                      \
      ::trajlut::collision::cuda::throw_cuda_error(trajlut_cuda_err_, #expr, __FILE__, __LINE__); \
  } while (0)

// Number of CUDA devices usable by this process; 0 when the runtime reports
// none or fails (no driver, no device).  Thread-safe, queried once.
int usable_device_count();
// Makes sure the calling thread's current device has a context and returns
// its index; throws std::runtime_error with the runtime's reason when no
// device is usable.  Thread-safe (the runtime serializes context creation).
int init_device();
// Properties of `device`, cached after the first query (thread-safe).
const cudaDeviceProp& device_properties(int device);

// Device memory that only grows: reserve(n) keeps the allocation when it is
// large enough, so buffers are reused across calls.  Move-only.
template <class T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  explicit DeviceBuffer(std::size_t n) { reserve(n); }
  DeviceBuffer(DeviceBuffer&& o) noexcept : p_(std::exchange(o.p_, nullptr)), cap_(std::exchange(o.cap_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(cap_, o.cap_);
    return *this;
  }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  // Errors on release cannot be reported from a destructor; a failed
  // cudaFree means the context is already broken.
  ~DeviceBuffer() { cudaFree(p_); }
  void reserve(std::size_t n) {
    if (n <= cap_) return;
    cudaFree(p_);
    p_ = nullptr;
    cap_ = 0;
    void* p = nullptr;
    TRAJLUT_CUDA_CHECK(cudaMalloc(&p, n * sizeof(T)));
    p_ = static_cast<T*>(p);
    cap_ = n;
  }
  T* data() const { return p_; }
  std::size_t capacity() const { return cap_; }

 private:
  T* p_ = nullptr;
  std::size_t cap_ = 0;
};

// Page-locked host memory (fast, truly asynchronous copies), grow-only.
// Kernels may also read and write it in place (zero-copy: their loads and
// stores cross PCIe) through device_data().
template <class T>
class PinnedBuffer {
 public:
  PinnedBuffer() = default;
  PinnedBuffer(PinnedBuffer&& o) noexcept : p_(std::exchange(o.p_, nullptr)), cap_(std::exchange(o.cap_, 0)) {}
  PinnedBuffer& operator=(PinnedBuffer&& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(cap_, o.cap_);
    return *this;
  }
  PinnedBuffer(const PinnedBuffer&) = delete;
  PinnedBuffer& operator=(const PinnedBuffer&) = delete;
  ~PinnedBuffer() { cudaFreeHost(p_); }
  void reserve(std::size_t n) {
    if (n <= cap_) return;
    cudaFreeHost(p_);
    p_ = nullptr;
    cap_ = 0;
    void* p = nullptr;
    TRAJLUT_CUDA_CHECK(cudaMallocHost(&p, n * sizeof(T)));
    p_ = static_cast<T*>(p);
    cap_ = n;
  }
  T* data() const { return p_; }
  // The same memory addressed from kernels.  Under unified addressing (every
  // 64-bit process; the caller checks cudaDeviceProp::unifiedAddressing)
  // memory from cudaMallocHost is accessible from every device at the host's
  // pointer value (CUDA runtime API, "Unified Addressing": automatic mapping
  // of host allocated host memory), so no cudaHostGetDevicePointer call.
  T* device_data() const { return p_; }
  std::size_t capacity() const { return cap_; }

 private:
  T* p_ = nullptr;
  std::size_t cap_ = 0;
};

class Stream {
 public:
  Stream() { TRAJLUT_CUDA_CHECK(cudaStreamCreateWithFlags(&s_, cudaStreamNonBlocking)); }
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;
  ~Stream() { cudaStreamDestroy(s_); }
  cudaStream_t get() const { return s_; }
  void synchronize() const { TRAJLUT_CUDA_CHECK(cudaStreamSynchronize(s_)); }

 private:
  cudaStream_t s_ = nullptr;
};

class Event {
 public:
  Event() { TRAJLUT_CUDA_CHECK(cudaEventCreate(&e_)); }
  Event(const Event&) = delete;
  Event& operator=(const Event&) = delete;
  ~Event() { cudaEventDestroy(e_); }
  void record(cudaStream_t s) { TRAJLUT_CUDA_CHECK(cudaEventRecord(e_, s)); }
  // Milliseconds from `start` to this event (both recorded, this one completed).
  float elapsed_ms_since(const Event& start) const {
    TRAJLUT_CUDA_CHECK(cudaEventSynchronize(e_));
    float ms = 0;
    TRAJLUT_CUDA_CHECK(cudaEventElapsedTime(&ms, start.e_, e_));
    return ms;
  }

 private:
  cudaEvent_t e_ = nullptr;
};

// Work queued on a stream once, captured as a CUDA graph and relaunched as
// one operation (a single host call however many kernels it holds: the
// launches' host cost is paid at capture).  The graph keeps the kernels'
// arguments as they were at capture, so the owner captures again whenever
// an argument (a pointer, a size) would change.  Move-only.
class CapturedGraph {
 public:
  CapturedGraph() = default;
  CapturedGraph(const CapturedGraph&) = delete;
  CapturedGraph& operator=(const CapturedGraph&) = delete;
  ~CapturedGraph() { reset(); }
  bool empty() const { return exec_ == nullptr; }
  void reset() noexcept {
    if (exec_ != nullptr) cudaGraphExecDestroy(exec_);
    exec_ = nullptr;
  }
  // Replaces the graph by what enqueue(stream) queues on `stream` (captured,
  // not run).  If enqueue or the capture fails, the capture is ended (the
  // stream usable again), the graph left empty and the error rethrown.
  template <class F>
  void capture(cudaStream_t stream, F&& enqueue) {
    reset();
    TRAJLUT_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
    try {
      enqueue(stream);
    } catch (...) {
      cudaGraph_t partial = nullptr;
      cudaStreamEndCapture(stream, &partial);
      if (partial != nullptr) cudaGraphDestroy(partial);
      cudaGetLastError();  // the capture's own error, if any, is not the one reported
      throw;
    }
    cudaGraph_t graph = nullptr;
    TRAJLUT_CUDA_CHECK(cudaStreamEndCapture(stream, &graph));
    const cudaError_t e = cudaGraphInstantiate(&exec_, graph, 0);
    cudaGraphDestroy(graph);
    if (e != cudaSuccess) {
      exec_ = nullptr;
      throw_cuda_error(e, "cudaGraphInstantiate(&exec_, graph, 0)", __FILE__, __LINE__);
    }
  }
  void launch(cudaStream_t stream) const { TRAJLUT_CUDA_CHECK(cudaGraphLaunch(exec_, stream)); }

 private:
  cudaGraphExec_t exec_ = nullptr;
};

}  // namespace trajlut::collision::cuda
