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

# asmplan_embed_json(TARGET JSON HEADER_IN): data embedded at build time, so that the installed executables
# need no source tree. HEADER_IN (a *.h.in in the calling folder) holds one raw string literal
# R"DELIM(@VAR@)DELIM"; the JSON file's text becomes @VAR@ in <build>/generated/<folder>/<HEADER_IN
# without .in>, which TARGET can include as "<folder>/<header>". JSON must not contain ")DELIM".
function(asmplan_embed_json target json header_in)
  get_filename_component(json ${json} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  get_filename_component(header_in ${header_in} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  file(READ ${header_in} template)
  if(NOT template MATCHES "R\"([A-Za-z0-9_]+)\\(@([A-Za-z0-9_]+)@\\)")
    message(FATAL_ERROR "${header_in} must hold one raw string literal R\"DELIM(@VAR@)DELIM\"")
  endif()
  set(delimiter ${CMAKE_MATCH_1})
  set(var ${CMAKE_MATCH_2})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${json})
  file(READ ${json} ${var})
  string(FIND "${${var}}" ")${delimiter}" delimiter_at)
  if(NOT delimiter_at EQUAL -1)
    get_filename_component(json_name ${json} NAME)
    message(FATAL_ERROR "${json_name} must not contain the raw-string delimiter )${delimiter}")
  endif()
  file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  get_filename_component(header ${header_in} NAME)
  string(REGEX REPLACE "\\.in$" "" header ${header})
  configure_file(${header_in} ${CMAKE_CURRENT_BINARY_DIR}/generated/${folder}/${header} @ONLY)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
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
