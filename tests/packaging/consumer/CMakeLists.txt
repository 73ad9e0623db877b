# A downstream project that links the installed compensator through find_package(xmrsim).
cmake_minimum_required(VERSION 3.22)
project(xmrsim_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(xmrsim 0.2 REQUIRED COMPONENTS compensator)
add_executable(app main.cc)
target_link_libraries(app PRIVATE xmr::compensator)
