# fuzz.cmake — libFuzzer harnesses for every parser (-DRTRT_FUZZ=ON with
# CC=clang, and -DRTRT_SANITIZE=address,undefined as `make test-fuzz` sets).
# The library and the app are built with fuzzer coverage (fuzzer-no-link);
# each harness links libFuzzer's main. ctest entries (label "fuzz") run each
# harness over its checked-in corpus plus RTRT_FUZZ_TEST_SECONDS of fresh
# inputs; they exist only where clang's libFuzzer links.
option(RTRT_FUZZ "build the libFuzzer harnesses under tests/fuzz (needs clang)" OFF)
set(RTRT_FUZZ_TEST_SECONDS 5 CACHE STRING "seconds of fresh inputs per harness in ctest")

if(RTRT_FUZZ)
  include(CheckCSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
  set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer")
  check_c_source_compiles("
    #include <stddef.h>
    #include <stdint.h>
    int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }"
    RTRT_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT RTRT_HAVE_LIBFUZZER)
    message(WARNING "RTRT_FUZZ: ${CMAKE_C_COMPILER} cannot link -fsanitize=fuzzer (use CC=clang): no fuzz harnesses")
  endif()
  if(NOT RTRT_SANITIZE MATCHES "address")
    message(WARNING "RTRT_FUZZ without -DRTRT_SANITIZE=address,undefined finds only crashes, not memory errors")
  endif()
endif()

if(RTRT_FUZZ AND RTRT_HAVE_LIBFUZZER)
  target_compile_options(rtrt_core PRIVATE -fsanitize=fuzzer-no-link)
  # the tool's commands, for the plot, simulate and command-line harnesses:
  # every app source but main.c (globbed, so a new command file joins)
  file(GLOB RTRT_FUZZ_APP_SOURCES ${CMAKE_SOURCE_DIR}/app/*.c)
  list(REMOVE_ITEM RTRT_FUZZ_APP_SOURCES ${CMAKE_SOURCE_DIR}/app/main.c)
  add_library(rtrt_app_fuzz STATIC ${RTRT_FUZZ_APP_SOURCES})
  target_compile_options(rtrt_app_fuzz PRIVATE -fsanitize=fuzzer-no-link)
  target_include_directories(rtrt_app_fuzz PRIVATE ${CJSON_INCLUDE})
  target_link_libraries(rtrt_app_fuzz PUBLIC rtrt_core ${CJSON_LIB} ${CMAKE_DL_LIBS})

  set(RTRT_FUZZ_HARNESSES scene nrrd nifti raw mesh texture plot simulate cli)
  foreach(h ${RTRT_FUZZ_HARNESSES})
    add_executable(fuzz_${h} tests/fuzz/fuzz_${h}.c)
    target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
    target_include_directories(fuzz_${h} PRIVATE ${CJSON_INCLUDE})
    if(h STREQUAL "plot" OR h STREQUAL "simulate" OR h STREQUAL "cli")
      target_link_libraries(fuzz_${h} PRIVATE rtrt_app_fuzz)
    else()
      target_link_libraries(fuzz_${h} PRIVATE rtrt_core)
    endif()
    add_test(NAME fuzz.${h}
      COMMAND sh ${CMAKE_SOURCE_DIR}/tests/fuzz/run_fuzz.sh $<TARGET_FILE:fuzz_${h}>
              ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/${h} ${RTRT_FUZZ_TEST_SECONDS} -seed=1)
    # a fixed seed: the fresh inputs of `make test` are the same each run, so
    # CI fails on a regression, not on a new library bug found by chance
    # (`make fuzz` explores with random seeds)
    set_tests_properties(fuzz.${h} PROPERTIES LABELS "fuzz" TIMEOUT 300)
  endforeach()
endif()
