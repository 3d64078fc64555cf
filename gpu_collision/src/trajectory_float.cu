// Trajectory-layout kernels and DeviceModel in float.
#include "trajectory_kernels.cuh"

namespace trajlut::collision::cuda {

template class DeviceModel<float>;
template void merge_group_minima<float>(const detail::MinCandidate<float>*, int, int, std::vector<FrameMinimum>&);

}  // namespace trajlut::collision::cuda
