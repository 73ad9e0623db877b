# xmr_set_warnings(<target>): the project's warning set, applied to every first-party target.
function(xmr_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wfloat-conversion)
endfunction()

# xmr_add_library(<name> [HEADER_ONLY] SOURCES ...): a module library xmr_<name> with the alias
# xmr::<name> (the same name once installed), headers included from the repository root
# ("compensator/lagging_domain.h"), installed under <prefix>/include/xmrsim/<folder>/ with the
# headers of its folder, and exported in the xmrsim package.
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
  target_include_directories(xmr_${name} ${_scope} $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                             $<INSTALL_INTERFACE:${XMR_INSTALL_INCLUDEDIR}>)
  target_compile_features(xmr_${name} ${_scope} cxx_std_20)
  # A sanitized static library needs the sanitizer runtime wherever it is linked: the installed
  # package says so, so that a consumer of a sanitizer build links.
  if(XMR_SANITIZERS)
    string(REPLACE ";" "," _san "${XMR_SANITIZERS}")
    target_link_options(xmr_${name} INTERFACE $<INSTALL_INTERFACE:-fsanitize=${_san}>)
  endif()
  xmr_install_target(xmr_${name})
endfunction()
