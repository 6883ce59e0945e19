# rheoview: the live view in a browser (libmicrohttpd). It shares rheoctl's connection code
# (../conn.c, ../reply.c). The page's files are copied next to the build's bin/ as
# share/rheod/www, the place rheoview looks for them in a build (../share/rheod/www beside
# the binary), and installed to DATADIR/rheod/www, which it finds from the installed bin/.
pkg_check_modules(MHD IMPORTED_TARGET libmicrohttpd)
if(NOT MHD_FOUND)
  message(WARNING "libmicrohttpd not found (apt-get install libmicrohttpd-dev): rheoview is not built")
  return()
endif()
add_executable(rheoview main.c state.c http.c ../conn.c ../reply.c)
target_include_directories(rheoview PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rheoview PRIVATE rheod_protocol PkgConfig::MHD Threads::Threads m)
rheod_warnings(rheoview)

file(GLOB_RECURSE RHEOVIEW_WWW CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/www/*)
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/share/rheod/www/index.html
  COMMAND ${CMAKE_COMMAND} -E remove_directory ${PROJECT_BINARY_DIR}/share/rheod/www
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/www
          ${PROJECT_BINARY_DIR}/share/rheod/www
  DEPENDS ${RHEOVIEW_WWW}
  COMMENT "Copying rheoview's page to share/rheod/www")
add_custom_target(rheoview_www ALL DEPENDS ${PROJECT_BINARY_DIR}/share/rheod/www/index.html)
add_dependencies(rheoview rheoview_www)

include(GNUInstallDirs)
install(TARGETS rheoview RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY www/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rheod/www)
# The installed binary finds them relative to itself (any --prefix at install time works):
# the path from BINDIR to DATADIR/rheod/www, or DATADIR's own when that is absolute.
if(IS_ABSOLUTE "${CMAKE_INSTALL_DATADIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}")
  set(RHEOVIEW_WWW_INSTALLED "${CMAKE_INSTALL_FULL_DATADIR}/rheod/www")
else()
  file(RELATIVE_PATH RHEOVIEW_WWW_INSTALLED /p/${CMAKE_INSTALL_BINDIR}
       /p/${CMAKE_INSTALL_DATADIR}/rheod/www)
endif()
target_compile_definitions(rheoview PRIVATE RHEOVIEW_WWW_INSTALLED="${RHEOVIEW_WWW_INSTALLED}")
