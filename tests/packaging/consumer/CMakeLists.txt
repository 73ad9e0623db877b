# A downstream C++-only project (`project(c CXX)`, as most are) linking the installed package.
# XMR_COMPONENTS: the components to ask for ("" asks without COMPONENTS: the whole installation).
# The I/O consumer is built when the io component is asked for, or the whole package with it.
cmake_minimum_required(VERSION 3.22)
project(c CXX)
set(CMAKE_CXX_STANDARD 20)
set(XMR_COMPONENTS "" CACHE STRING "components to ask for (empty: find_package without COMPONENTS)")
if(XMR_COMPONENTS)
  find_package(xmrsim 0.2 REQUIRED COMPONENTS ${XMR_COMPONENTS})
else()
  find_package(xmrsim 0.2 REQUIRED)
endif()
add_executable(app main.cc)
target_link_libraries(app PRIVATE xmr::compensator)
if("io" IN_LIST XMR_COMPONENTS OR (NOT XMR_COMPONENTS AND xmrsim_io_FOUND))
  add_executable(io_app io_main.cc)
  target_link_libraries(io_app PRIVATE xmr::io)
endif()
