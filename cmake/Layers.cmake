# Folders are layers: each layer folder is one CMake target that exposes only its own folder.
#
# throwbench_layer(<target> FOLDER <folder> [DEPS <targets>...] [PRIVATE_DEPS <targets>...])
#
# A layer's headers are included by their path from the repository root ("problem/model/model.hpp"),
# but the repository root is on no include path: each target exports a folder of its own in the build
# tree holding one link, <folder> -> the source folder. A file therefore sees the headers of its own layer
# and of the layers it links (DEPS, transitively) and nothing else, so an include from a higher layer
# fails to build (tests/layering/ checks both the rule and that it fails).
function(throwbench_layer target)
  cmake_parse_arguments(L "" "FOLDER" "DEPS;PRIVATE_DEPS" ${ARGN})
  set(_root ${CMAKE_BINARY_DIR}/layers/${target})
  set(_link ${_root}/${L_FOLDER})
  get_filename_component(_parent ${_link} DIRECTORY)
  file(MAKE_DIRECTORY ${_parent})
  if(NOT IS_SYMLINK ${_link})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${L_FOLDER} ${_link} SYMBOLIC)
  endif()
  file(GLOB _sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${L_FOLDER}/*.cpp)
  if(_sources)
    add_library(${target} STATIC ${_sources})
    set(_scope PUBLIC)
  else()
    add_library(${target} INTERFACE)
    set(_scope INTERFACE)
  endif()
  target_include_directories(${target} ${_scope} ${_root})
  target_link_libraries(${target} ${_scope} ${L_DEPS})
  if(L_PRIVATE_DEPS)
    target_link_libraries(${target} PRIVATE ${L_PRIVATE_DEPS})
  endif()
  set_property(GLOBAL APPEND PROPERTY THROWBENCH_LAYERS "${target}=${L_FOLDER}")
endfunction()
