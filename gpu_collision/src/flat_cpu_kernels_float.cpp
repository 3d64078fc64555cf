// The vectorized CPU flat kernels in float (see flat_cpu_kernels.h).
#include "flat_cpu_kernels.h"

namespace trajlut::collision::detail {

TRAJLUT_FLAT_KERNELS(Sphere, Sphere, float)
TRAJLUT_FLAT_KERNELS(Sphere, Capsule, float)
TRAJLUT_FLAT_KERNELS(Sphere, Obb, float)
TRAJLUT_FLAT_KERNELS(Sphere, Aabb, float)
TRAJLUT_FLAT_KERNELS(Capsule, Capsule, float)
TRAJLUT_FLAT_KERNELS(Obb, Obb, float)
TRAJLUT_FLAT_KERNELS(Obb, Aabb, float)

}  // namespace trajlut::collision::detail
