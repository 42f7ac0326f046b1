# A small program that uses an installed drn through find_package(drn).
cmake_minimum_required(VERSION 3.22)
project(drn_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(drn REQUIRED)
add_executable(drn_consumer main.cpp)
target_link_libraries(drn_consumer PRIVATE drn::dsp drn::data)
