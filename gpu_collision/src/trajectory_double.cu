// Trajectory-layout kernels and DeviceModel in double.
#include "trajectory_kernels.cuh"

namespace trajlut::collision::cuda {

template class DeviceModel<double>;
template void merge_group_minima<double>(const detail::MinCandidate<double>*, int, int, std::vector<FrameMinimum>&);

}  // namespace trajlut::collision::cuda
