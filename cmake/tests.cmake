# Every tests/<label>/*.c is one test program, labelled by its directory. Programs print one
# PASS/FAIL line per check and exit non-zero on any failure. Shell tests (*.sh) in the same
# directories are run with bash and get the segflux binary and source dir as arguments.
# The physics tests that also run with the mixed-precision contact law ([run] precision =
# mixed, docs/precision.md), as <name>_mixed with "--precision mixed".
set(SEGFLUX_MIXED_TESTS physics_collisions physics_settled_bed physics_gas_energy physics_threads)
file(GLOB SEGFLUX_TEST_DIRS LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/tests/*)
foreach(dir ${SEGFLUX_TEST_DIRS})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(label ${dir} NAME)
  file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.c)
  foreach(src ${srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${label}_${name} ${src})
    target_include_directories(${label}_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${label}_${name} PRIVATE segflux_lib)
    segflux_warnings(${label}_${name})
    add_test(NAME ${label}_${name} COMMAND ${label}_${name})
    # Exit code 77 means "skipped" here too (tests/browser: no Chromium installed).
    set_tests_properties(${label}_${name} PROPERTIES LABELS ${label} SKIP_RETURN_CODE 77
      ENVIRONMENT "SEGFLUX_SOURCE_DIR=${PROJECT_SOURCE_DIR};SEGFLUX_BIN=$<TARGET_FILE:segflux>")
    if(${label}_${name} IN_LIST SEGFLUX_MIXED_TESTS)
      add_test(NAME ${label}_${name}_mixed COMMAND ${label}_${name} --precision mixed)
      set_tests_properties(${label}_${name}_mixed PROPERTIES LABELS ${label})
    endif()
  endforeach()
  file(GLOB shs CONFIGURE_DEPENDS ${dir}/*.sh)
  foreach(sh ${shs})
    get_filename_component(name ${sh} NAME_WE)
    add_test(NAME ${label}_${name} COMMAND bash ${sh} $<TARGET_FILE:segflux> ${PROJECT_SOURCE_DIR})
    # Exit code 77 means "skipped" (a tool such as pvpython is not installed).
    set_tests_properties(${label}_${name} PROPERTIES LABELS ${label} SKIP_RETURN_CODE 77)
  endforeach()
endforeach()
