# A project outside the tree that uses an installed trajlut: find_package and
# the lookup library (run by tests/CMakeLists.txt's downstream test).
cmake_minimum_required(VERSION 3.25)
project(trajlut_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(trajlut 0.1 REQUIRED)

add_executable(trajlut_downstream main.cpp)
target_link_libraries(trajlut_downstream PRIVATE trajlut::store)
