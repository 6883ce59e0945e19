# rheod-validate: rheod's side of the LAMMPS comparison (docs/validation.md).
add_executable(rheod-validate rheod_validate.c)
target_link_libraries(rheod-validate PRIVATE rheod_core)
rheod_warnings(rheod-validate)
