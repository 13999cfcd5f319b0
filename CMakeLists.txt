cmake_minimum_required(VERSION 3.18)
project(sphlab LANGUAGES CXX VERSION ${SKBUILD_PROJECT_VERSION})
add_subdirectory(engine)
