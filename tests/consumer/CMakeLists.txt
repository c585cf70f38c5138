# A project of its own that uses coverpath only through its installed package.
cmake_minimum_required(VERSION 3.25)
project(coverpath_consumer LANGUAGES CXX)
find_package(coverpath REQUIRED CONFIG)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE coverpath::coverpath)
