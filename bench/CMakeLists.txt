# rheod-bench: the core's speed, and speed against accuracy (bench/run.sh, docs/performance.md).
add_executable(rheod-bench bench.c)
# bench.c times the team of a step (team.h, a model internal)
target_link_libraries(rheod-bench PRIVATE rheod_core rheod_model_internal)
rheod_warnings(rheod-bench)
