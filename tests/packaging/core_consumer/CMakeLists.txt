# A firmware-style consumer: C99 only, the installed core header and nothing else of xmrsim.
cmake_minimum_required(VERSION 3.22)
project(xmrsim_core_consumer LANGUAGES C)
set(XMRSIM_INCLUDE_DIR "" CACHE PATH "<prefix>/include (the header is <xmrsim/compensator/lagging_domain_core.h>)")
add_executable(core main.c)
set_target_properties(core PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(core PRIVATE ${XMRSIM_INCLUDE_DIR})
target_compile_options(core PRIVATE -Wall -Wextra -pedantic -Werror)
