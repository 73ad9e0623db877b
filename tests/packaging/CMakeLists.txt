# Packaging tests: `cmake --install` into a temporary prefix with C++-only and C99 consumers, a
# compensator-only configure that must not search for any third-party package.
add_test(NAME Packaging.InstallTreeServesFindPackageAndTheCoreHeader
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} $<IF:$<BOOL:${XMR_BUILD_SIMULATOR}>,1,0>)
set_tests_properties(Packaging.InstallTreeServesFindPackageAndTheCoreHeader PROPERTIES
                     TIMEOUT 300 PASS_REGULAR_EXPRESSION "install and consumers: ok")
add_test(NAME Packaging.CompensatorOnlyNeedsNoThirdPartyPackage
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_compensator_only.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(Packaging.CompensatorOnlyNeedsNoThirdPartyPackage PROPERTIES
                     TIMEOUT 600 PASS_REGULAR_EXPRESSION "compensator-only configure: ok")
# Headers are included as installed ("xmrsim/compensator/calibration.h") everywhere in the tree.
add_test(NAME Packaging.EveryIncludeIsSpelledAsInstalled
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_include_spelling.py
                 ${PROJECT_SOURCE_DIR})
