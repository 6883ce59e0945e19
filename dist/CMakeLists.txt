# SPDX-License-Identifier: GPL-3.0-or-later
# What `cmake --install build --prefix P` puts under P (docs/install.md): the programs, the
# protocol and campaign scripts, librheod with its headers, pkg-config and CMake package
# files, man pages, bash completion and a systemd unit.  Every path is relative to the
# prefix given at install time (GNUInstallDirs), so any --prefix works.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---- programs (rheoview installs itself: client/rheoview/CMakeLists.txt) ----
set(RHEOD_INSTALL_PROGRAMS rheod rheoctl rheod-series rheod-seed-scatter)
foreach(t ${RHEOD_INSTALL_PROGRAMS})
  if(TARGET ${t})
    install(TARGETS ${t} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# ---- protocol and campaign scripts: DATADIR/rheod/{protocols,campaign}, with installed.sh
# (the path from there to BINDIR) that tells them where rheoctl and rheod are ----
function(rheod_rel out from to)
  if(IS_ABSOLUTE "${from}" OR IS_ABSOLUTE "${to}")
    set(${out} "${CMAKE_INSTALL_PREFIX}/${to}" PARENT_SCOPE) # not relocatable then
    if(IS_ABSOLUTE "${to}")
      set(${out} "${to}" PARENT_SCOPE)
    endif()
  else()
    file(RELATIVE_PATH rel /p/${from} /p/${to})
    set(${out} "${rel}" PARENT_SCOPE)
  endif()
endfunction()
rheod_rel(RHEOD_REL_BINDIR ${CMAKE_INSTALL_DATADIR}/rheod/protocols ${CMAKE_INSTALL_BINDIR})
configure_file(installed.sh.in ${PROJECT_BINARY_DIR}/dist/installed.sh @ONLY)
foreach(dir protocols campaign)
  file(GLOB scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/client/${dir}/*.sh)
  install(PROGRAMS ${scripts} DESTINATION ${CMAKE_INSTALL_DATADIR}/rheod/${dir})
  install(FILES ${PROJECT_BINARY_DIR}/dist/installed.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/rheod/${dir})
endforeach()
# the campaigns of docs/reproduction.md, as examples of the format
file(GLOB campaigns CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/campaigns/*.txt)
install(FILES ${campaigns} DESTINATION ${CMAKE_INSTALL_DATADIR}/rheod/campaigns)
# the Python client (docs/python.md): one standard-library module, found with
# PYTHONPATH=PREFIX/share/rheod/python
install(FILES ${PROJECT_SOURCE_DIR}/client/python/rheod.py DESTINATION ${CMAKE_INSTALL_DATADIR}/rheod/python)
# the converter to the flat, 3-D padded H5MD that MDAnalysis reads (docs/files.md)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/client/h5md-flat.py DESTINATION ${CMAKE_INSTALL_BINDIR}
        RENAME rheod-h5md-flat)
rheod_rel(RHEOD_REL_DATADIR ${CMAKE_INSTALL_BINDIR} ${CMAKE_INSTALL_DATADIR})
configure_file(rheod-script.in ${PROJECT_BINARY_DIR}/dist/rheod-script @ONLY)
install(PROGRAMS ${PROJECT_BINARY_DIR}/dist/rheod-script DESTINATION ${CMAKE_INSTALL_BINDIR})

# ---- librheod: pkg-config and the CMake package (the targets: core/CMakeLists.txt) ----
if(TARGET rheod_shared)
  # rheod.pc relative to its own place (${pcfiledir}), so that the prefix may move
  set(RHEOD_PC_PREFIX "\${pcfiledir}/../..")
  if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
    set(RHEOD_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  else()
    file(RELATIVE_PATH rel /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
    string(REGEX REPLACE "/$" "" rel "${rel}")
    set(RHEOD_PC_PREFIX "\${pcfiledir}/${rel}")
  endif()
  foreach(v LIBDIR INCLUDEDIR)
    if(IS_ABSOLUTE "${CMAKE_INSTALL_${v}}")
      set(RHEOD_PC_${v} "${CMAKE_INSTALL_${v}}")
    else()
      set(RHEOD_PC_${v} "\${prefix}/${CMAKE_INSTALL_${v}}")
    endif()
  endforeach()
  # the static library's dependencies, as linker flags
  set(RHEOD_PC_LIBS_PRIVATE "")
  foreach(lib ${RHEOD_LIB_DEPS})
    if(lib MATCHES "^/")
      get_filename_component(d ${lib} DIRECTORY)
      get_filename_component(n ${lib} NAME_WE)
      string(REGEX REPLACE "^lib" "" n ${n})
      if(NOT d MATCHES "^/(usr/)?lib(/x86_64-linux-gnu)?$")
        string(APPEND RHEOD_PC_LIBS_PRIVATE " -L${d}")
      endif()
      string(APPEND RHEOD_PC_LIBS_PRIVATE " -l${n}")
    else()
      string(APPEND RHEOD_PC_LIBS_PRIVATE " -l${lib}")
    endif()
  endforeach()
  string(STRIP "${RHEOD_PC_LIBS_PRIVATE}" RHEOD_PC_LIBS_PRIVATE)
  configure_file(rheod.pc.in ${PROJECT_BINARY_DIR}/dist/rheod.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/dist/rheod.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

  set(RHEOD_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/rheod)
  install(EXPORT rheodTargets NAMESPACE rheod:: DESTINATION ${RHEOD_CMAKE_DIR})
  configure_package_config_file(rheodConfig.cmake.in ${PROJECT_BINARY_DIR}/dist/rheodConfig.cmake
                                INSTALL_DESTINATION ${RHEOD_CMAKE_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/dist/rheodConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/dist/rheodConfig.cmake
                ${PROJECT_BINARY_DIR}/dist/rheodConfigVersion.cmake
          DESTINATION ${RHEOD_CMAKE_DIR})
endif()

# ---- man pages: rheod-protocol(7) is docs/protocol.md, rheod(1) its "Starting the
# daemon" between a head and a tail written here; rheoctl(1) is written by hand ----
find_program(RHEOD_AWK NAMES awk mawk gawk REQUIRED)
string(TIMESTAMP RHEOD_MAN_DATE "%Y-%m-%d" UTC) # honours SOURCE_DATE_EPOCH
set(man ${PROJECT_BINARY_DIR}/share/man)
set(md2man ${RHEOD_AWK} -f ${CMAKE_CURRENT_SOURCE_DIR}/man/md2man.awk -v date=${RHEOD_MAN_DATE}
    -v version=${PROJECT_VERSION})
add_custom_command(OUTPUT ${man}/man7/rheod-protocol.7
  COMMAND ${CMAKE_COMMAND} -E make_directory ${man}/man7
  COMMAND ${md2man} -v title=rheod-protocol -v section=7
          -v "summary=the line protocol of rheod, the virtual rheometer"
          -v tailfile=${CMAKE_CURRENT_SOURCE_DIR}/man/rheod-protocol.7.tail
          ${PROJECT_SOURCE_DIR}/docs/protocol.md > ${man}/man7/rheod-protocol.7
  DEPENDS ${PROJECT_SOURCE_DIR}/docs/protocol.md man/md2man.awk man/rheod-protocol.7.tail
  COMMENT "rheod-protocol.7 from docs/protocol.md" VERBATIM)
add_custom_command(OUTPUT ${man}/man1/rheod.1
  COMMAND ${CMAKE_COMMAND} -E make_directory ${man}/man1
  COMMAND ${md2man} -v title=rheod -v section=1
          -v "summary=virtual rheometer daemon: a sheared suspension of frictional disks"
          -v "from=## Starting the daemon" -v "upto=## Lines and words"
          -v headfile=${CMAKE_CURRENT_SOURCE_DIR}/man/rheod.1.head
          -v tailfile=${CMAKE_CURRENT_SOURCE_DIR}/man/rheod.1.tail
          ${PROJECT_SOURCE_DIR}/docs/protocol.md > ${man}/man1/rheod.1
  DEPENDS ${PROJECT_SOURCE_DIR}/docs/protocol.md man/md2man.awk man/rheod.1.head
          man/rheod.1.tail
  COMMENT "rheod.1 from docs/protocol.md" VERBATIM)
configure_file(man/rheoctl.1.in ${man}/man1/rheoctl.1 @ONLY)
add_custom_target(rheod_man ALL DEPENDS ${man}/man7/rheod-protocol.7 ${man}/man1/rheod.1)
install(FILES ${man}/man1/rheod.1 ${man}/man1/rheoctl.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${man}/man7/rheod-protocol.7 DESTINATION ${CMAKE_INSTALL_MANDIR}/man7)

# ---- bash completion: the commands and streams of docs/protocol.md, the keys and presets
# of core/model/params.c ----
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/docs/protocol.md ${PROJECT_SOURCE_DIR}/core/model/params.c)
file(STRINGS ${PROJECT_SOURCE_DIR}/docs/protocol.md heads REGEX "^### `[a-z-]+`$")
string(REGEX REPLACE "### `([a-z-]+)`" "\\1" RHEOD_COMMANDS "${heads}")
string(REPLACE ";" " " RHEOD_COMMANDS "${RHEOD_COMMANDS}")
file(STRINGS ${PROJECT_SOURCE_DIR}/core/model/params.c rows REGEX "^ *{\"[a-z_0-9]+\", '[dle]'")
string(REGEX REPLACE " *{\"([a-z_0-9]+)\", '[dle]'[^;]*" "\\1" RHEOD_PARAM_KEYS "${rows}")
string(REPLACE ";" " " RHEOD_PARAM_KEYS "${RHEOD_PARAM_KEYS}")
file(STRINGS ${PROJECT_SOURCE_DIR}/core/model/params.c prow REGEX "preset_names\\[\\] = ")
string(REGEX REPLACE ".*= {(.*), NULL}.*" "\\1" RHEOD_PRESETS "${prow}")
string(REGEX REPLACE "[\", ]+" " " RHEOD_PRESETS "${RHEOD_PRESETS}")
string(STRIP "${RHEOD_PRESETS}" RHEOD_PRESETS)
file(READ ${PROJECT_SOURCE_DIR}/docs/protocol.md doc)
string(REGEX MATCHALL "\n\\| `[a-z]+` \\| `data " srows "${doc}")
string(REGEX REPLACE "\n\\| `([a-z]+)` \\| `data " "\\1" RHEOD_STREAMS "${srows}")
string(REPLACE ";" " " RHEOD_STREAMS "${RHEOD_STREAMS}")
configure_file(bash-completion/rheoctl.in
               ${PROJECT_BINARY_DIR}/share/bash-completion/completions/rheoctl @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/share/bash-completion/completions/rheoctl
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)

# ---- systemd unit: its ExecStart names the rheod of the prefix installed to, so it is
# written at install time (--prefix P is known only then) ----
if(IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}")
  set(bindir_at_install "${CMAKE_INSTALL_BINDIR}")
else()
  set(bindir_at_install "\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}")
endif()
install(CODE "
  set(RHEOD_BINDIR \"${bindir_at_install}\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/rheod.service.in\"
                 \"${PROJECT_BINARY_DIR}/dist/rheod.service\" @ONLY)
  file(INSTALL \"${PROJECT_BINARY_DIR}/dist/rheod.service\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\")")

install(FILES ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/README.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
