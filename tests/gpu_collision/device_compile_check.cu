// Compile-only check (no GPU needed): every ordered pair of signed_distance
// instantiated in device code for float and double.
#include "trajlut/gpu_collision/signed_distance.h"

namespace trajlut::collision {


template <class S, class A, class B>
__device__ void accumulate(const A& a, const B& b, DistanceResult<S>* out, int& k) {
  out[k++] = signed_distance(a, b);
}

template <class S>
__global__ void all_pairs(const Sphere<S>* s, const Capsule<S>* c, const Obb<S>* o, const Aabb<S>* a,
                          DistanceResult<S>* out) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  DistanceResult<S>* r = out + 16 * i;
  int k = 0;
  accumulate(s[i], s[i], r, k), accumulate(s[i], c[i], r, k), accumulate(s[i], o[i], r, k), accumulate(s[i], a[i], r, k);
  accumulate(c[i], s[i], r, k), accumulate(c[i], c[i], r, k), accumulate(c[i], o[i], r, k), accumulate(c[i], a[i], r, k);
  accumulate(o[i], s[i], r, k), accumulate(o[i], c[i], r, k), accumulate(o[i], o[i], r, k), accumulate(o[i], a[i], r, k);
  accumulate(a[i], s[i], r, k), accumulate(a[i], c[i], r, k), accumulate(a[i], o[i], r, k), accumulate(a[i], a[i], r, k);
}



// Explicit instantiations: the kernels exist in the object for both scalars.
template __global__ void all_pairs<float>(const Sphere<float>*, const Capsule<float>*, const Obb<float>*,
                                          const Aabb<float>*, DistanceResult<float>*);
template __global__ void all_pairs<double>(const Sphere<double>*, const Capsule<double>*, const Obb<double>*,
                                           const Aabb<double>*, DistanceResult<double>*);

}  // namespace trajlut::collision
