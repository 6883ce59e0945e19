# A user's project against the installed librheod, found with find_package(rheod)
# (tests/test_install.sh configures it with CMAKE_PREFIX_PATH=the prefix).
# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.18)
project(rheod_user LANGUAGES C)
find_package(rheod 0.1 REQUIRED)
add_executable(sample sample.c)
target_link_libraries(sample PRIVATE rheod::rheod m)
add_executable(sample_static sample.c)
target_link_libraries(sample_static PRIVATE rheod::rheod_static m)
