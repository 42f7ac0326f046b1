# libFuzzer targets for the readers (needs clang: -DDRN_BUILD_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++).
# Each target compiles the reader sources it fuzzes itself, so that they carry the fuzzer's
# coverage instrumentation and AddressSanitizer/UBSan (the drn::data library does not).
if(NOT DRN_BUILD_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DRN_BUILD_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++); found ${CMAKE_CXX_COMPILER_ID}")
endif()
set(DRN_FUZZ_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(DRN_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)

# ---- fuzz_cfg: TI .cfg and JSON radar readers ----
add_executable(fuzz_cfg fuzz_cfg.cpp
  ${DRN_FUZZ_ROOT}/data/src/radar_config.cpp
  ${DRN_FUZZ_ROOT}/data/src/ti_cfg.cpp
  ${DRN_FUZZ_ROOT}/data/src/radar_json.cpp
  ${DRN_FUZZ_ROOT}/data/src/radar_info.cpp
  ${DRN_FUZZ_ROOT}/data/src/boards.cpp)
target_include_directories(fuzz_cfg PRIVATE ${DRN_FUZZ_ROOT}/data/include)
target_compile_features(fuzz_cfg PRIVATE cxx_std_20)
target_compile_options(fuzz_cfg PRIVATE ${DRN_FUZZ_FLAGS})
target_link_options(fuzz_cfg PRIVATE ${DRN_FUZZ_FLAGS})
target_link_libraries(fuzz_cfg PRIVATE nlohmann_json::nlohmann_json)
if(DRN_BUILD_TESTS)
  # A short run seeded with the example configurations. libFuzzer writes new inputs into the first
  # corpus directory, so that one lives in the build tree and configs/ stays read-only.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus_cfg)
  add_test(NAME fuzz.cfg_smoke
    COMMAND fuzz_cfg -runs=10000 -seed=1 ${CMAKE_CURRENT_BINARY_DIR}/corpus_cfg ${DRN_FUZZ_ROOT}/configs)
  set_tests_properties(fuzz.cfg_smoke PROPERTIES TIMEOUT 300)
endif()

# ---- fuzz_npy, fuzz_bin: capture readers (.npy; DCA1000 .bin and UDP packet recordings) ----
# Seeds in seeds/{npy,bin} (small hand-built files) are copied to the build tree, so the smoke
# runs' corpus additions never touch the source tree.
set(DRN_FUZZ_CAPTURE_SOURCES
  ${DRN_FUZZ_ROOT}/data/src/capture.cpp
  ${DRN_FUZZ_ROOT}/data/src/dca1000_bin.cpp
  ${DRN_FUZZ_ROOT}/data/src/npy.cpp
  ${DRN_FUZZ_ROOT}/data/src/radar_config.cpp
  ${DRN_FUZZ_ROOT}/data/src/ti_cfg.cpp
  ${DRN_FUZZ_ROOT}/data/src/radar_json.cpp
  ${DRN_FUZZ_ROOT}/data/src/radar_info.cpp
  ${DRN_FUZZ_ROOT}/data/src/boards.cpp)
foreach(reader npy bin)
  add_executable(fuzz_${reader} fuzz_${reader}.cpp ${DRN_FUZZ_CAPTURE_SOURCES})
  target_include_directories(fuzz_${reader} PRIVATE ${DRN_FUZZ_ROOT}/data/include)
  target_compile_features(fuzz_${reader} PRIVATE cxx_std_20)
  target_compile_options(fuzz_${reader} PRIVATE ${DRN_FUZZ_FLAGS})
  target_link_options(fuzz_${reader} PRIVATE ${DRN_FUZZ_FLAGS})
  target_link_libraries(fuzz_${reader} PRIVATE nlohmann_json::nlohmann_json)
  file(COPY ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${reader}/ DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/corpus_${reader})
  if(DRN_BUILD_TESTS)
    add_test(NAME fuzz.${reader}_smoke
      COMMAND fuzz_${reader} -runs=20000 -seed=1 -max_len=4096 ${CMAKE_CURRENT_BINARY_DIR}/corpus_${reader})
    set_tests_properties(fuzz.${reader}_smoke PROPERTIES TIMEOUT 300)
  endif()
endforeach()
