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

# librheod, the installed form of the same core (docs/install.md): its sources compiled once
# more, position-independent, into a shared and a static library.  rheod_core above stays
# what the programs and tests of this tree link (not PIC: the force loop's calls are not
# routed through the PLT).  -fno-semantic-interposition keeps calls inside the library
# direct and inlinable; the link dependencies are PRIVATE (the public headers include only
# the C library's), listed for the static library's users in rheod.pc and rheodTargets.cmake.
option(RHEOD_INSTALL_LIB "Build librheod (shared and static) for installation" ON)
if(RHEOD_INSTALL_LIB)
  add_library(rheod_pic OBJECT ${RHEOD_CORE_SOURCES})
  set_target_properties(rheod_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(rheod_pic PRIVATE -fno-semantic-interposition)
  target_include_directories(rheod_pic PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_C_INCLUDE_DIRS}
                             ${GSL_INCLUDE_DIRS})
  if(OpenMP_C_FOUND)
    target_compile_options(rheod_pic PRIVATE ${OpenMP_C_FLAGS})
    target_compile_definitions(rheod_pic PRIVATE RHEOD_HAVE_OPENMP=1)
  endif()
  rheod_warnings(rheod_pic)
  # the same stable (LAMMPS-comparable, bit-reproducible) float options as rheod_core's
  # (set_source_files_properties above applies to every target of this directory)
  set(RHEOD_LIB_DEPS ${GSL_LIBRARIES} ${HDF5_C_LIBRARIES} m)
  if(OpenMP_C_FOUND)
    list(APPEND RHEOD_LIB_DEPS ${OpenMP_C_LIBRARIES})
  endif()
  set(RHEOD_LIB_DEPS ${RHEOD_LIB_DEPS} PARENT_SCOPE)
  include(GNUInstallDirs)
  foreach(kind SHARED STATIC)
    string(TOLOWER ${kind} k)
    add_library(rheod_${k} ${kind} $<TARGET_OBJECTS:rheod_pic>)
    add_library(rheod::rheod_${k} ALIAS rheod_${k})
    set_target_properties(rheod_${k} PROPERTIES OUTPUT_NAME rheod EXPORT_NAME rheod_${k})
    target_link_libraries(rheod_${k} PRIVATE ${RHEOD_LIB_DEPS})
    target_include_directories(rheod_${k} INTERFACE
                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  endforeach()
  set_target_properties(rheod_shared PROPERTIES VERSION ${PROJECT_VERSION}
                        SOVERSION ${PROJECT_VERSION_MAJOR})
  if(OpenMP_C_FOUND)
    target_link_options(rheod_shared PRIVATE ${OpenMP_C_FLAGS})
  endif()
  # the public API: what it takes to make, prepare and step a sample and read its
  # observables (sim.h and what it includes, and the error codes it returns)
  set(RHEOD_PUBLIC_HEADERS sim.h params.h control.h error.h)
  list(TRANSFORM RHEOD_PUBLIC_HEADERS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
  install(FILES ${RHEOD_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rheod)
  install(TARGETS rheod_shared rheod_static EXPORT rheodTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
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
