# The simulator library. No I/O here except the HDF5 module (h5md.c, checkpoint.c).
file(GLOB RHEOD_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(FILTER RHEOD_CORE_SOURCES EXCLUDE REGEX "fuzz_.*\\.c$")
add_library(rheod_core STATIC ${RHEOD_CORE_SOURCES})
target_include_directories(rheod_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rheod_core PUBLIC GSL::gsl GSL::gslcblas ${HDF5_C_LIBRARIES} m)
target_include_directories(rheod_core PUBLIC ${HDF5_C_INCLUDE_DIRS})
if(OpenMP_C_FOUND)
  target_link_libraries(rheod_core PUBLIC OpenMP::OpenMP_C)
  target_compile_definitions(rheod_core PUBLIC RHEOD_HAVE_OPENMP=1)
endif()
rheod_warnings(rheod_core)
# The particle loops are written branch-free for the vectoriser, which keeps selects as
# selects only when it may assume that floating-point operations do not trap (no program
# here unmasks FP exceptions) and that sqrt() need not set errno.  Neither changes a result:
# no reassociation, no contraction (docs/performance.md).
set_source_files_properties(integrate.c contact.c neighbor.c PROPERTIES COMPILE_OPTIONS
                            "-fno-trapping-math;-fno-math-errno;-ffp-contract=off")
# libFuzzer targets for the file readers (fuzz_lammps, fuzz_checkpoint): the core's sources
# built again with the fuzzer's coverage, so that it steers into them
if(RHEOD_FUZZ)
  file(GLOB RHEOD_CORE_FUZZERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c)
  foreach(src ${RHEOD_CORE_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src} ${RHEOD_CORE_SOURCES})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_C_INCLUDE_DIRS})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -g -Wno-pass-failed)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE GSL::gsl GSL::gslcblas ${HDF5_C_LIBRARIES} m)
    if(OpenMP_C_FOUND)
      target_link_libraries(${name} PRIVATE OpenMP::OpenMP_C)
      target_compile_definitions(${name} PRIVATE RHEOD_HAVE_OPENMP=1)
    endif()
  endforeach()
endif()
