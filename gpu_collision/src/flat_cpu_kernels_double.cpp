// The vectorized CPU flat kernels in double (see flat_cpu_kernels.h).
#include "flat_cpu_kernels.h"

namespace trajlut::collision::detail {

TRAJLUT_FLAT_KERNELS(Sphere, Sphere, double)
TRAJLUT_FLAT_KERNELS(Sphere, Capsule, double)
TRAJLUT_FLAT_KERNELS(Sphere, Obb, double)
TRAJLUT_FLAT_KERNELS(Sphere, Aabb, double)
TRAJLUT_FLAT_KERNELS(Capsule, Capsule, double)
TRAJLUT_FLAT_KERNELS(Obb, Obb, double)
TRAJLUT_FLAT_KERNELS(Obb, Aabb, double)

}  // namespace trajlut::collision::detail
