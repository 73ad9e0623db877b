# -DXMR_SANITIZERS=address;undefined builds everything with those sanitizers.
if(XMR_SANITIZERS)
  string(REPLACE ";" "," _xmr_san "${XMR_SANITIZERS}")
  message(STATUS "xmrsim: sanitizers ${_xmr_san}")
  add_compile_options(-fsanitize=${_xmr_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_xmr_san})
endif()

# -DXMR_FUZZ=ON (clang): every target gets libFuzzer's coverage instrumentation, so that the
# fuzz targets of tests/fuzz explore the readers' code; combine with XMR_SANITIZERS.
if(XMR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "XMR_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
