# One GoogleTest executable per module; each is registered with CTest test by test.
include(GoogleTest)
set(ASMPLAN_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(ASMPLAN_SAMPLES ${CMAKE_SOURCE_DIR}/samples)

function(asmplan_test name)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    return()
  endif()
  foreach(lib ${ARGN})
    if(NOT TARGET ${lib})
      return()
    endif()
  endforeach()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    ASMPLAN_TEST_DATA="${ASMPLAN_TEST_DATA}" ASMPLAN_SAMPLES="${ASMPLAN_SAMPLES}"
    ASMPLAN_BIN="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

asmplan_test(test_core asmplan_core)
asmplan_test(test_importers asmplan_importers)
asmplan_test(test_geom asmplan_geom asmplan_contacts)
asmplan_test(test_motion asmplan_motion asmplan_contacts)
asmplan_test(test_contacts asmplan_contacts)
asmplan_test(test_ndbg asmplan_ndbg asmplan_contacts)
asmplan_test(test_constraints asmplan_constraints asmplan_contacts)
asmplan_test(test_render asmplan_render)
asmplan_test(test_pipeline asmplan_pipeline)
asmplan_test(test_plan_replay asmplan_pipeline asmplan_contacts)
asmplan_test(test_tolerance asmplan_pipeline asmplan_contacts)

# The fuzz targets' regression inputs, replayed (issue 16).
include(${CMAKE_SOURCE_DIR}/fuzz/replay.cmake)
asmplan_test(test_dfa asmplan_pipeline asmplan_importers asmplan_contacts)

# The report's 3D viewer in headless Chromium (tests/browser/viewer_test.py, issue 15): skipped (exit 77)
# with a message when no Chromium is installed. It runs `asmplan run` on samples/bolted, so it needs the
# driver and the stages built (`make test` builds everything).
find_program(ASMPLAN_CHROMIUM NAMES chromium chromium-browser google-chrome)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME browser.viewer
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer_test.py
                   --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --samples ${ASMPLAN_SAMPLES}
                   --chromium "${ASMPLAN_CHROMIUM}")
  set_tests_properties(browser.viewer PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS browser RUN_SERIAL TRUE)
endif()
asmplan_test(test_workflow asmplan_pipeline)
