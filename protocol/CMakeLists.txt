# Line framing, parsing, reply formatting and the listeners' address: pure functions, no I/O, no libuv.  The error
# words are core/error/'s (the wire vocabulary), included as "error.h" like everywhere else.
set(RHEOD_PROTOCOL_SOURCES addr.c format.c line.c parse.c)
add_library(rheod_protocol STATIC ${RHEOD_PROTOCOL_SOURCES})
target_include_directories(rheod_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rheod_protocol PUBLIC rheod_error m)
rheod_warnings(rheod_protocol)
if(RHEOD_FUZZ)
  foreach(name fuzz_parse)
    add_executable(${name} ${name}.c ${RHEOD_PROTOCOL_SOURCES})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                               $<TARGET_PROPERTY:rheod_error,INTERFACE_INCLUDE_DIRECTORIES>)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -g)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE m)
  endforeach()
endif()
