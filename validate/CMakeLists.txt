# rheod-validate: rheod's side of the LAMMPS comparison (docs/validation.md).
add_executable(rheod-validate rheod_validate.c)
target_link_libraries(rheod-validate PRIVATE rheod_core)
rheod_warnings(rheod-validate)

# rheod-seed-scatter: reported errors against the scatter of independent seeds.
add_executable(rheod-seed-scatter seed_scatter.c)
target_link_libraries(rheod-seed-scatter PRIVATE rheod_core)
rheod_warnings(rheod-seed-scatter)
