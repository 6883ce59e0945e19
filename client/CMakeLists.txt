# rheoview (the live view in a browser) has a folder of its own: the glob below is rheoctl's.
add_subdirectory(rheoview)
file(GLOB RHEOD_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
if(RHEOD_CLIENT_SOURCES)
  add_executable(rheoctl ${RHEOD_CLIENT_SOURCES})
  target_link_libraries(rheoctl PRIVATE rheod_protocol)
  rheod_warnings(rheoctl)
endif()
add_subdirectory(analysis)
