# A project outside the tree that uses the installed package: find_package(mnemo) and one file
# linking mnemo::reference (tests/install/run_install_test.cmake configures, builds and runs it).
cmake_minimum_required(VERSION 3.18)
project(mnemo_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mnemo 0.1 REQUIRED)
message(STATUS "mnemo_DIR=${mnemo_DIR}")

add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE mnemo::reference)
