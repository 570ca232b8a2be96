# A tiny application outside the project that finds the installed LightDiffusion package.
cmake_minimum_required(VERSION 3.16)
project(LightDiffusionDownstream C CXX)
find_package(LightDiffusion REQUIRED)
add_executable(downstream main.cxx)
target_link_libraries(downstream PRIVATE LightDiffusion::Filters VTK::CommonCore
  VTK::CommonDataModel VTK::CommonExecutionModel)
