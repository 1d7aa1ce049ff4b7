# A project outside the tree that finds the installed rtrt (tests/test_install.sh):
#   cmake -S tests/embed -B B -DCMAKE_PREFIX_PATH=PREFIX && cmake --build B
cmake_minimum_required(VERSION 3.16)
project(embed_room C)
find_package(rtrt 0.6 REQUIRED)
add_executable(embed_room embed_room.c)
target_link_libraries(embed_room PRIVATE rtrt::rtrt)
