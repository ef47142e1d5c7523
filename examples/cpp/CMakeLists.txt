# Example: using the aerialswing C++ core from a plain CMake project (e.g. a ROS 2 node).
#   cmake -S examples/cpp -B build/example && cmake --build build/example && build/example/plan_primitives
# Uses an installed aerialswing (find_package, after `cmake --install`) when there is one,
# otherwise this source tree through add_subdirectory.
cmake_minimum_required(VERSION 3.21)
project(aerialswing_example LANGUAGES CXX)

find_package(aerialswing CONFIG QUIET)
if(NOT aerialswing_FOUND)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. aerialswing EXCLUDE_FROM_ALL)
endif()

add_executable(plan_primitives plan_primitives.cpp)
target_link_libraries(plan_primitives PRIVATE aerialswing::core)
