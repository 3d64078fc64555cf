// Flat pair-list kernels, instantiated for the ten canonical pair types in float
// (one file per scalar type so the two compile in parallel).
#include "flat_kernels.cuh"

namespace trajlut::collision::cuda {

using S = float;
TRAJLUT_INSTANTIATE_FLAT(Sphere<S>, Sphere<S>)
TRAJLUT_INSTANTIATE_FLAT(Sphere<S>, Capsule<S>)
TRAJLUT_INSTANTIATE_FLAT(Sphere<S>, Obb<S>)
TRAJLUT_INSTANTIATE_FLAT(Sphere<S>, Aabb<S>)
TRAJLUT_INSTANTIATE_FLAT(Capsule<S>, Capsule<S>)
TRAJLUT_INSTANTIATE_FLAT(Capsule<S>, Obb<S>)
TRAJLUT_INSTANTIATE_FLAT(Capsule<S>, Aabb<S>)
TRAJLUT_INSTANTIATE_FLAT(Obb<S>, Obb<S>)
TRAJLUT_INSTANTIATE_FLAT(Obb<S>, Aabb<S>)
TRAJLUT_INSTANTIATE_FLAT(Aabb<S>, Aabb<S>)

}  // namespace trajlut::collision::cuda
