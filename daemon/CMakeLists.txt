# The data directory's path policy (datadir.c): a library of its own so that
# tests/test_datadir.c links it alone.
add_library(rheod_datadir STATIC datadir.c)
target_include_directories(rheod_datadir PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rheod_datadir PUBLIC rheod_error)
rheod_warnings(rheod_datadir)

add_executable(rheod affinity.c cmd_analysis.c cmd_drive.c cmd_files.c cmd_measure.c
               cmd_sample.c cmd_session.c cmd_stress.c commands.c engine.c listen.c log.c
               main.c queue.c server.c streams.c sweep.c)
target_link_libraries(rheod PRIVATE rheod_core rheod_datadir rheod_protocol PkgConfig::UV
                      Threads::Threads)
rheod_warnings(rheod)
add_dependencies(rheod rheod_commit)
target_include_directories(rheod PRIVATE ${PROJECT_BINARY_DIR}/gen)
