cmake_minimum_required(VERSION 3.18)
project(asmplan VERSION 0.1.0 LANGUAGES CXX C)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# Every include is rooted at the top of the tree: #include "core/assembly.h".
include_directories(${CMAKE_SOURCE_DIR})

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 QUIET)
if(NOT CLI11_FOUND)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  set_target_properties(CLI11::CLI11 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${CLI11_INCLUDE_DIR})
endif()

enable_testing()
find_package(GTest REQUIRED)

# asmplan_stage(NAME DEPS...): the folder's library asmplan_NAME is every *.cpp in it but *_main.cpp;
# each FOO_main.cpp becomes the thin executable asmplan-FOO (build/bin/). EXE_DEPS lists extra libraries
# that only the executables link (the plan executable wires the contacts stage into ndbg/, say).
function(asmplan_stage name)
  cmake_parse_arguments(S "" "" "DEPS;EXE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  file(GLOB mains CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_main.cpp)
  if(mains)
    list(REMOVE_ITEM sources ${mains})
  endif()
  if(sources)
    add_library(asmplan_${name} ${sources})
    target_link_libraries(asmplan_${name} PUBLIC asmplan_core ${S_DEPS})
    set(lib asmplan_${name})
  endif()
  foreach(main ${mains})
    get_filename_component(exe ${main} NAME_WE)
    string(REGEX REPLACE "_main$" "" exe ${exe})
    add_executable(asmplan-${exe} ${main})
    target_link_libraries(asmplan-${exe} PRIVATE ${lib} asmplan_core CLI11::CLI11 ${S_EXE_DEPS})
  endforeach()
endfunction()

add_subdirectory(core)
foreach(stage geom motion tools importers contacts ndbg constraints render pipeline)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
if(EXISTS ${CMAKE_SOURCE_DIR}/samples/CMakeLists.txt)
  add_subdirectory(samples)   # generators of synthetic products
endif()
add_subdirectory(bench)     # benchmark programs, EXCLUDE_FROM_ALL
add_subdirectory(tests)
