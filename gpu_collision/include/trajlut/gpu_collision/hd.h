#pragma once
// One numeric body for host and device: every geometry function is marked
// TRAJLUT_HD so the CPU batch path and the CUDA kernels call the same code.
#if defined(__CUDACC__)
#define TRAJLUT_HD __host__ __device__ __forceinline__
#else
#define TRAJLUT_HD inline
#endif
