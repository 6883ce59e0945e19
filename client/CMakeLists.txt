# rheoview (the live view in a browser) has a folder of its own: the sources below are rheoctl's.
add_subdirectory(rheoview)
add_executable(rheoctl conn.c follow.c progress.c reply.c rheoctl.c script.c)
target_link_libraries(rheoctl PRIVATE rheod_protocol)
rheod_warnings(rheoctl)
add_subdirectory(analysis)
