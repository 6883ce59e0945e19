cmake_minimum_required(VERSION 3.18)
project(rheod VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -O2 alone leaves the force loop unvectorised; -O3 without -ffast-math keeps results
# reproducible bit for bit across runs of one build (determinism is a requirement).
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG")

option(RHEOD_WERROR "Treat warnings as errors" OFF)
set(RHEOD_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(RHEOD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(BUILD_TESTING "Build the tests" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

find_package(PkgConfig REQUIRED)
pkg_check_modules(UV REQUIRED IMPORTED_TARGET libuv)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
find_package(OpenMP COMPONENTS C)

# Warnings are PRIVATE to each of our targets, never global.
function(rheod_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wstrict-prototypes
                         -Wmissing-prototypes -Wno-unused-parameter)
  if(RHEOD_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(RHEOD_SANITIZE)
  add_compile_options(-fsanitize=${RHEOD_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${RHEOD_SANITIZE})
endif()

add_compile_definitions(RHEOD_VERSION="${PROJECT_VERSION}")
# rheod_commit.h: the commit the binaries were built from (rheod --version), checked at
# every build
add_custom_target(rheod_commit ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PROJECT_BINARY_DIR}/gen/rheod_commit.h
          -P ${PROJECT_SOURCE_DIR}/cmake/commit.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/gen/rheod_commit.h
  COMMENT "rheod_commit.h")

add_subdirectory(core)
add_subdirectory(protocol)
add_subdirectory(daemon)
add_subdirectory(client)
if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/validate/CMakeLists.txt)
  add_subdirectory(validate)
endif()
# installation (docs/install.md): last, it names the targets of the folders above
add_subdirectory(dist)
