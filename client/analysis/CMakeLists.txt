# rheod-series: analysis of a stress series after the fact, with the core's detector and fit.
add_executable(rheod-series rheod_series.c)
target_link_libraries(rheod-series PRIVATE rheod_analysis)
rheod_warnings(rheod-series)
