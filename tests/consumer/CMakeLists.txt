# SPDX-License-Identifier: MIT
# A user's project: finds an installed kinetrack and links the umbrella target.
cmake_minimum_required(VERSION 3.20)
project(kinetrack_consumer LANGUAGES CXX)
find_package(kinetrack 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE kinetrack::kinetrack)
