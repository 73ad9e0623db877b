# xmr_set_warnings(<target>): the project's warning set, applied to every first-party target.
function(xmr_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wfloat-conversion)
endfunction()

# xmr_make_include_root(): the build's headers spelled as installed ones,
# "xmrsim/compensator/calibration.h": XMR_INCLUDE_ROOT (build/include) holds xmrsim/<folder>, a
# link to each module folder of the source tree, and is the only include directory of the
# modules. (The source tree itself is on no module's include path, so a header spelled without
# the prefix does not compile.)
function(xmr_make_include_root)
  set(root ${PROJECT_BINARY_DIR}/include)
  file(MAKE_DIRECTORY ${root}/xmrsim)
  foreach(folder common compensator scale sensor dynamics fitting sim io app)
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${root}/xmrsim/${folder} SYMBOLIC)
  endforeach()
  set(XMR_INCLUDE_ROOT ${root} PARENT_SCOPE)
endfunction()

# xmr_add_library(<name> [HEADER_ONLY] SOURCES ...): a module library xmr_<name> with the alias
# xmr::<name> (the same name once installed), headers included with the project prefix
# ("xmrsim/compensator/lagging_domain.h", in the build as once installed), installed under
# <prefix>/include/xmrsim/<folder>/ with the headers of its folder, and exported in the xmrsim
# package.
function(xmr_add_library name)
  cmake_parse_arguments(ARG "HEADER_ONLY" "" "SOURCES" ${ARGN})
  if(ARG_HEADER_ONLY)
    add_library(xmr_${name} INTERFACE)
    set(_scope INTERFACE)
  else()
    add_library(xmr_${name} ${ARG_SOURCES})
    set(_scope PUBLIC)
    xmr_set_warnings(xmr_${name})
  endif()
  add_library(xmr::${name} ALIAS xmr_${name})
  set_target_properties(xmr_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(xmr_${name} ${_scope} $<BUILD_INTERFACE:${XMR_INCLUDE_ROOT}>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(xmr_${name} ${_scope} cxx_std_20)
  # A sanitized static library needs the sanitizer runtime wherever it is linked: the installed
  # package says so, so that a consumer of a sanitizer build links.
  if(XMR_SANITIZERS)
    string(REPLACE ";" "," _san "${XMR_SANITIZERS}")
    target_link_options(xmr_${name} INTERFACE $<INSTALL_INTERFACE:-fsanitize=${_san}>)
  endif()
  xmr_install_target(xmr_${name})
endfunction()
