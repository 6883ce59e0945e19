# The simulator's libraries, one folder each (README.md, "Layout"):
#   rheod_error     error/     the error codes and their words, also the wire vocabulary
#                              (protocol/, client/ and daemon/ include "error.h" from here)
#   rheod_model     model/     a sample and its step: no file, no HDF5.  Public headers in
#                              model/include/ (sim.h and what it includes, lees_edwards.h);
#                              the headers beside the sources (state.h, contact.h, ...) are
#                              its internals, on no other target's include path
#   rheod_analysis  analysis/  what is measured from a sample's public interface (measure,
#                              stats, hist, corr, switch)
#   rheod_io        io/        the files (H5MD, checkpoints, LAMMPS data, the isolated
#                              reader): links HDF5
#   rheod_core      the three above, for the programs
# rheod_model_internal gives model/'s private headers to what must see a sample's whole
# state: rheod_io (a checkpoint stores all of it) and the programs that say so by linking it
# (the tests that build or inspect a state directly: tests/CMakeLists.txt; rheod-bench's
# team timing).  Nothing else can include state.h.
set(RHEOD_ERROR_SOURCES error/error.c)
set(RHEOD_MODEL_SOURCES model/sim.c model/params.c model/control.c model/team.c
    model/contact.c model/integrate.c model/neighbor.c model/prepare.c)
set(RHEOD_ANALYSIS_SOURCES analysis/measure.c analysis/stats.c analysis/hist.c
    analysis/corr.c analysis/switch.c)
set(RHEOD_IO_SOURCES io/h5md.c io/checkpoint.c io/lammps_data.c io/isolate.c)
set(RHEOD_ERROR_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/error)
set(RHEOD_MODEL_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/model/include)
set(RHEOD_MODEL_PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/model)
set(RHEOD_ANALYSIS_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/analysis)
set(RHEOD_IO_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/io)

add_library(rheod_error STATIC ${RHEOD_ERROR_SOURCES})
target_include_directories(rheod_error PUBLIC ${RHEOD_ERROR_INCLUDE})
rheod_warnings(rheod_error)

# The threads of a step are core/model/team.c's (pthreads): OpenMP, where the compiler has
# it, only compiles the `omp simd` loops (RH_SIMD, model/simd.h); it runs no thread.
add_library(rheod_model STATIC ${RHEOD_MODEL_SOURCES})
target_include_directories(rheod_model PUBLIC ${RHEOD_MODEL_INCLUDE} PRIVATE ${RHEOD_MODEL_PRIVATE})
target_link_libraries(rheod_model PUBLIC rheod_error GSL::gsl GSL::gslcblas Threads::Threads m)
if(OpenMP_C_FOUND)
  target_link_libraries(rheod_model PRIVATE OpenMP::OpenMP_C)
endif()
rheod_warnings(rheod_model)
# The particle loops are written branch-free for the vectoriser, which keeps selects as
# selects only when it may assume that floating-point operations do not trap (no program
# here unmasks FP exceptions) and that sqrt() need not set errno.  Neither changes a result:
# no reassociation, no contraction (docs/performance.md).
set_source_files_properties(model/integrate.c model/contact.c model/neighbor.c PROPERTIES
                            COMPILE_OPTIONS "-fno-trapping-math;-fno-math-errno;-ffp-contract=off")

add_library(rheod_model_internal INTERFACE)
target_include_directories(rheod_model_internal INTERFACE ${RHEOD_MODEL_PRIVATE})
target_link_libraries(rheod_model_internal INTERFACE rheod_model)

add_library(rheod_analysis STATIC ${RHEOD_ANALYSIS_SOURCES})
target_include_directories(rheod_analysis PUBLIC ${RHEOD_ANALYSIS_INCLUDE})
target_link_libraries(rheod_analysis PUBLIC rheod_model rheod_error GSL::gsl GSL::gslcblas m)
rheod_warnings(rheod_analysis)

add_library(rheod_io STATIC ${RHEOD_IO_SOURCES})
target_include_directories(rheod_io PUBLIC ${RHEOD_IO_INCLUDE} ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(rheod_io PUBLIC rheod_model rheod_analysis rheod_error ${HDF5_C_LIBRARIES}
                      PRIVATE rheod_model_internal)
rheod_warnings(rheod_io)

add_library(rheod_core INTERFACE)
target_link_libraries(rheod_core INTERFACE rheod_model rheod_analysis rheod_io rheod_error)

set(RHEOD_CORE_SOURCES ${RHEOD_ERROR_SOURCES} ${RHEOD_MODEL_SOURCES} ${RHEOD_ANALYSIS_SOURCES}
    ${RHEOD_IO_SOURCES})
list(TRANSFORM RHEOD_CORE_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
set(RHEOD_CORE_INCLUDES ${RHEOD_ERROR_INCLUDE} ${RHEOD_MODEL_INCLUDE} ${RHEOD_MODEL_PRIVATE}
    ${RHEOD_ANALYSIS_INCLUDE} ${RHEOD_IO_INCLUDE} ${HDF5_C_INCLUDE_DIRS})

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
  target_include_directories(rheod_pic PRIVATE ${RHEOD_CORE_INCLUDES} ${GSL_INCLUDE_DIRS})
  if(OpenMP_C_FOUND)
    target_compile_options(rheod_pic PRIVATE ${OpenMP_C_FLAGS})
  endif()
  rheod_warnings(rheod_pic)
  # the same stable (LAMMPS-comparable, bit-reproducible) float options as rheod_model's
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
  # observables (sim.h and what it includes, and the error codes it returns), installed
  # flat as include/rheod/*.h
  set(RHEOD_PUBLIC_HEADERS model/include/sim.h model/include/params.h model/include/control.h
      error/error.h)
  list(TRANSFORM RHEOD_PUBLIC_HEADERS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
  install(FILES ${RHEOD_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rheod)
  install(TARGETS rheod_shared rheod_static EXPORT rheodTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
# libFuzzer targets for the file readers (io/fuzz_lammps.c, io/fuzz_checkpoint.c): the
# core's sources built again with the fuzzer's coverage, so that it steers into them
if(RHEOD_FUZZ)
  foreach(name fuzz_lammps fuzz_checkpoint)
    add_executable(${name} io/${name}.c ${RHEOD_CORE_SOURCES})
    target_include_directories(${name} PRIVATE ${RHEOD_CORE_INCLUDES})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -g -Wno-pass-failed)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE GSL::gsl GSL::gslcblas ${HDF5_C_LIBRARIES} Threads::Threads m)
    if(OpenMP_C_FOUND)
      target_link_libraries(${name} PRIVATE OpenMP::OpenMP_C)
    endif()
  endforeach()
endif()
