// Session 13 probe (not project code): what the host side of one small CUDA call costs on the GPU
// machine.  Build: nvcc -O2 -arch=sm_90 -o host_probe host_probe.cu
#include <cuda_runtime.h>
#include <immintrin.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>
#include <functional>

#define CK(x) do { cudaError_t e = (x); if (e != cudaSuccess) { std::printf("%s: %s\n", #x, cudaGetErrorString(e)); return 1; } } while (0)
using Clock = std::chrono::steady_clock;

__global__ void reader(const double* in, double* out, int n) {
  asm volatile("griddepcontrol.launch_dependents;");
  double s = 0;
  for (int i = threadIdx.x; i < n; i += blockDim.x) s += in[blockIdx.x * 0 + i];
  if (s == 12345.0) out[0] = s;
}
__global__ void dependent(double* out) {
  asm volatile("griddepcontrol.wait;");
  if (threadIdx.x == 0 && out[blockIdx.x] == 12345.0) out[blockIdx.x] = 1;
}

template <class F> double median_us(int reps, F&& f) {
  std::vector<double> t(reps);
  for (int i = 0; i < reps + 50; ++i) {
    const auto t0 = Clock::now();
    f();
    const auto t1 = Clock::now();
    if (i >= 50) t[i - 50] = std::chrono::duration<double, std::micro>(t1 - t0).count();
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

int main() {
  const int reps = 3000;
  const int n = 28800 / 8;  // catch's poses: 300 x 96 B
  cudaStream_t s;
  CK(cudaSetDevice(0));
  CK(cudaStreamCreateWithFlags(&s, cudaStreamNonBlocking));
  double *h, *d, *src;
  CK(cudaMallocHost(&h, n * 8));
  CK(cudaMalloc(&d, 1 << 20));
  CK(cudaMemset(d, 0, 1 << 20));
  src = new double[n];
  for (int i = 0; i < n; ++i) src[i] = i, h[i] = i;
  std::vector<double> plain(n);
  // 1. clock and runtime calls
  volatile long long sink = 0;
  std::printf("steady_clock::now: %.3f us\n", median_us(reps, [&] { for (int i = 0; i < 100; ++i) sink += Clock::now().time_since_epoch().count(); }) / 100);
  std::printf("cudaSetDevice(0): %.3f us\n", median_us(reps, [&] { for (int i = 0; i < 10; ++i) cudaSetDevice(0); }) / 10);
  std::printf("cudaStreamSynchronize idle: %.3f us\n", median_us(reps, [&] { cudaStreamSynchronize(s); }));
  // 2. the poses' cast: 28,800 B into pinned memory that a kernel read since (mapped), and into plain memory
  std::printf("memcpy 28800 B -> plain: %.3f us\n", median_us(reps, [&] { std::memcpy(plain.data(), src, n * 8); }));
  {
    std::vector<double> t;
    for (int i = 0; i < reps; ++i) {
      reader<<<30, 160, 0, s>>>(h, d, n);
      cudaStreamSynchronize(s);
      const auto t0 = Clock::now();
      std::memcpy(h, src, n * 8);
      t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    std::printf("memcpy 28800 B -> pinned, after a kernel read it in place: %.3f us (p90 %.3f)\n", t[t.size() / 2], t[t.size() * 9 / 10]);
  }
  std::printf("memcpy 28800 B -> pinned, back to back: %.3f us\n", median_us(reps, [&] { std::memcpy(h, src, n * 8); }));
  {
    // The evaluator's upload after a call: synchronize, cudaSetDevice, then the cast loop, each timed.
    std::vector<double> ts, tc;
    for (int i = 0; i < reps; ++i) {
      reader<<<30, 160, 0, s>>>(h, d, n);
      cudaStreamSynchronize(s);
      const auto t0 = Clock::now();
      cudaSetDevice(0);
      const auto t1 = Clock::now();
      for (int k = 0; k < n; ++k) h[k] = static_cast<double>(src[k]);
      const auto t2 = Clock::now();
      ts.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      tc.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
    }
    std::sort(ts.begin(), ts.end());
    std::sort(tc.begin(), tc.end());
    std::printf("after a synchronized call: cudaSetDevice %.3f us (p90 %.3f), cast loop %.3f us (p90 %.3f)\n",
                ts[ts.size() / 2], ts[ts.size() * 9 / 10], tc[tc.size() / 2], tc[tc.size() * 9 / 10]);
  }
  {
    // As in the planner: between two calls the solver's work evicts the pinned buffer's lines (here 8 MB of
    // other writes); then the 28,800 B copy with plain stores (each line read for ownership first) or with
    // streaming stores (whole lines written, nothing read).
    std::vector<double> junk(1 << 20, 1.0);
    std::vector<double> tp, tn;
    for (int i = 0; i < reps; ++i) {
      for (std::size_t k = 0; k < junk.size(); k += 8) junk[k] += 1.0;
      reader<<<30, 160, 0, s>>>(h, d, n);
      cudaStreamSynchronize(s);
      const bool nt = i % 2 == 1;
      const auto t0 = Clock::now();
      if (nt) {
        for (int k = 0; k < n; ++k) {
          long long bits;
          std::memcpy(&bits, src + k, 8);
          _mm_stream_si64(reinterpret_cast<long long*>(h + k), bits);
        }
        _mm_sfence();
      } else {
        for (int k = 0; k < n; ++k) h[k] = src[k];
      }
      (nt ? tn : tp).push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    std::sort(tp.begin(), tp.end());
    std::sort(tn.begin(), tn.end());
    std::printf("after 8 MB of other writes: plain stores %.3f us (p90 %.3f), streaming stores %.3f us (p90 %.3f)\n",
                tp[tp.size() / 2], tp[tp.size() * 9 / 10], tn[tn.size() / 2], tn[tn.size() * 9 / 10]);
  }
  // 3. launches: host cost of the enqueue, and enqueue + synchronize
  cudaLaunchAttribute pdl{};
  pdl.id = cudaLaunchAttributeProgrammaticStreamSerialization;
  pdl.val.programmaticStreamSerializationAllowed = 1;
  cudaLaunchConfig_t cfg{};
  cfg.gridDim = dim3(39); cfg.blockDim = dim3(256); cfg.stream = s; cfg.attrs = &pdl; cfg.numAttrs = 1;
  auto one = [&] { reader<<<30, 160, 0, s>>>(h, d, n); };
  auto two_pdl = [&] { reader<<<30, 160, 0, s>>>(h, d, n); cudaLaunchKernelEx(&cfg, dependent, d); };
  auto two_plain = [&] { reader<<<30, 160, 0, s>>>(h, d, n); dependent<<<39, 256, 0, s>>>(d); };
  cudaGraph_t g_pdl, g_plain;
  cudaGraphExec_t x_pdl, x_plain;
  CK(cudaStreamBeginCapture(s, cudaStreamCaptureModeThreadLocal)); two_pdl(); CK(cudaStreamEndCapture(s, &g_pdl));
  CK(cudaGraphInstantiate(&x_pdl, g_pdl, 0));
  CK(cudaStreamBeginCapture(s, cudaStreamCaptureModeThreadLocal)); two_plain(); CK(cudaStreamEndCapture(s, &g_plain));
  CK(cudaGraphInstantiate(&x_plain, g_plain, 0));
  auto graph_pdl = [&] { cudaGraphLaunch(x_pdl, s); };
  auto graph_plain = [&] { cudaGraphLaunch(x_plain, s); };
  auto report = [&](const char* name, auto&& f) {
    std::vector<double> enq, total;
    for (int i = 0; i < reps + 50; ++i) {
      const auto t0 = Clock::now();
      f();
      const auto t1 = Clock::now();
      cudaStreamSynchronize(s);
      const auto t2 = Clock::now();
      if (i >= 50) {
        enq.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        total.push_back(std::chrono::duration<double, std::micro>(t2 - t0).count());
      }
    }
    std::sort(enq.begin(), enq.end());
    std::sort(total.begin(), total.end());
    std::printf("%-34s enqueue %6.2f us, enqueue+sync %6.2f us (p10 %6.2f, p90 %6.2f)\n", name, enq[enq.size() / 2],
                total[total.size() / 2], total[total.size() / 10], total[total.size() * 9 / 10]);
  };
  report("one kernel (mapped read)", one);
  report("two kernels, plain", two_plain);
  report("two kernels, PDL", two_pdl);
  report("graph of two, plain edge", graph_plain);
  report("graph of two, captured PDL", graph_pdl);
  CK(cudaGetLastError());
  std::printf("done\n");
  return 0;
}
