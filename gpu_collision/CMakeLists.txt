# trajlut::gpu_collision — signed distance between sphere, capsule, OBB, AABB.
# Device math headers (include/.../pairs/) are shared by the CPU batch path and the kernels.
add_library(trajlut_gpu_collision INTERFACE)
add_library(trajlut::gpu_collision ALIAS trajlut_gpu_collision)
target_include_directories(trajlut_gpu_collision INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
