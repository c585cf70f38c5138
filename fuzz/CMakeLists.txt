# The fuzz harnesses (docs/testing.md, "Fuzzing"). One source serves twice:
# - in the fuzz build (COVERPATH_FUZZ, clang-14, `make fuzz`) it links
#   libFuzzer under ASan and UBSan: fuzz_NAME;
# - in every test build it links replay_main.cpp instead, and CTest passes
#   it the stored corpus (corpus/NAME: the seeds and every past finding), so
#   `make test` and `make test-asan` replay them: fuzz_corpus_NAME.

# name, source, format the mesh harness reads (empty: not a mesh harness)
set(COVERPATH_FUZZ_HARNESSES
  "stl|mesh_reader.cpp|.stl"
  "ply|mesh_reader.cpp|.ply"
  "obj|mesh_reader.cpp|.obj"
  "off|mesh_reader.cpp|.off"
  "3mf|mesh_reader.cpp|.3mf"
  "cell|cell_yaml.cpp|"
  "segmentation|segmentation_json.cpp|"
  "start|tour_start.cpp|")

foreach(entry IN LISTS COVERPATH_FUZZ_HARNESSES)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 name)
  list(GET fields 1 source)
  list(LENGTH fields count)
  set(extension "")
  if(count GREATER 2)
    list(GET fields 2 extension)
  endif()
  if(COVERPATH_FUZZ)
    set(target fuzz_${name})
    add_executable(${target} ${source})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    set(target coverpath_fuzz_replay_${name})
    add_executable(${target} ${source} replay_main.cpp)
    add_test(NAME fuzz_corpus_${name} COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_corpus_${name} PROPERTIES TIMEOUT 300)
  endif()
  coverpath_target_defaults(${target})
  target_link_libraries(${target} PRIVATE coverpath::coverpath)
  if(extension)
    target_compile_definitions(${target} PRIVATE COVERPATH_FUZZ_EXTENSION="${extension}")
  endif()
endforeach()
