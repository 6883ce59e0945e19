# rheod-bench: the core's speed, and speed against accuracy (bench/run.sh, docs/performance.md).
add_executable(rheod-bench bench.c)
target_link_libraries(rheod-bench PRIVATE rheod_core)
rheod_warnings(rheod-bench)
