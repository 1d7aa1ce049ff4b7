# tests.cmake — one ctest entry per test case. Label "threads": the threaded
# core, also run under ThreadSanitizer. Label "data": reads the two real data
# sets, installed by scripts/deps.sh from Debian's tachyon-doc and mricron-data
# (or found in the folder $RTRT_DATA names, as scripts/data_paths.sh does).
if(DEFINED ENV{RTRT_DATA})
  set(RTRT_MRI_FILE "$ENV{RTRT_DATA}/brain.256x256x109")
  set(RTRT_CH2_FILE "$ENV{RTRT_DATA}/ch2.nii.gz")
else()
  set(RTRT_MRI_FILE "/usr/share/doc/tachyon/examples/scenes/vol/brain.256x256x109")
  set(RTRT_CH2_FILE "/usr/share/mricron/templates/ch2.nii.gz")
endif()
set(RTRT_TEST_ENV "RTRT_DATA=$ENV{RTRT_DATA}")

function(rtrt_test exe)
  cmake_parse_arguments(T "" "" "LABELS;CASES" ${ARGN})
  add_executable(${exe} tests/${exe}.c)
  target_link_libraries(${exe} PRIVATE rtrt_core)
  target_include_directories(${exe} PRIVATE ${NIFTI_INCLUDE})
  target_compile_definitions(${exe} PRIVATE RTRT_MRI_FILE="${RTRT_MRI_FILE}" RTRT_CH2_FILE="${RTRT_CH2_FILE}")
  foreach(c ${T_CASES})
    string(REPLACE "test_" "" short ${exe})
    add_test(NAME ${short}.${c} COMMAND ${exe} ${c})
    set_tests_properties(${short}.${c} PROPERTIES TIMEOUT 300 LABELS "${T_LABELS}")
  endforeach()
endfunction()

rtrt_test(test_jobqueue CASES linear fixed static parse claims LABELS threads)
rtrt_test(test_barrier CASES episodes oversubscribed pool benchmark code_pages LABELS threads)
rtrt_test(test_bvh CASES random degenerate parallel_build build_threads empty wide packet blocker shadow_packet warm LABELS threads)
# bvh.packet traces on the calling thread only (its scenes build below the
# parallel build's threshold): ThreadSanitizer would spend 18 s on it and see
# no thread, so it runs in the release and ASan suites alone.
set_tests_properties(bvh.packet PROPERTIES LABELS "")
rtrt_test(test_geom CASES sphere triangle triangle4 quad_disc_plane box cylinder)
rtrt_test(test_shapes CASES generic names_errors LABELS threads)
rtrt_test(test_render CASES determinism tiles_once double_buffer accumulate errors frameless LABELS threads)
rtrt_test(test_image CASES png bands stream pfm failures LABELS threads)
# they read PNGs back through libpng, which librtrt opens only itself (16-bit writes)
target_link_libraries(test_image PRIVATE PNG::PNG)
# Outputs read back by other readers than rtrt's: EXR through OpenEXR's own
# decoder (OpenEXRCore) against the renderer's linear buffer and AOVs, the
# 16-bit PNG through libpng against the 8-bit one. Skipped (77) without OpenEXR.
add_executable(test_output tests/test_output.c)
target_link_libraries(test_output PRIVATE rtrt_core PNG::PNG)
if(RTRT_HAVE_OPENEXR)
  target_include_directories(test_output PRIVATE ${OPENEXR_INCLUDE})
  target_link_libraries(test_output PRIVATE ${OPENEXRCORE_LIB}) # it reads the EXR back; librtrt opens OpenEXRCore itself
  target_compile_definitions(test_output PRIVATE RTRT_TEST_HAVE_OPENEXR=1)
endif()
target_compile_definitions(test_output PRIVATE RTRT_CH2_FILE="${RTRT_CH2_FILE}")
foreach(c exr_library exr_cli png16 load_progress)
  add_test(NAME output.${c} COMMAND test_output ${c} $<TARGET_FILE:rtrt>)
  set_tests_properties(output.${c} PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS "threads")
endforeach()

add_test(NAME header.c11_pedantic
  COMMAND ${CMAKE_C_COMPILER} -std=c11 -pedantic -Werror -Wall -Wextra -fsyntax-only
          -I${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/tests/header_check.c)

add_executable(png_diff tests/png_diff.c)
target_link_libraries(png_diff PRIVATE PNG::PNG)
foreach(c usage render bench scaling scenes reference compare volume options scene_iso accel)
  add_test(NAME cli.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_cli.sh $<TARGET_FILE:rtrt> ${c})
  set_tests_properties(cli.${c} PROPERTIES TIMEOUT 300
    ENVIRONMENT "${RTRT_TEST_ENV};PNG_DIFF=$<TARGET_FILE:png_diff>")
endforeach()
# Animations: frames equal single renders (a 4-D series stepped by "step" keys too), the spline, MP4 through ffmpeg
# (skipped without it), bad path files, the progress bar on a pty only.
foreach(c frames series scene_path mp4 errors progress interrupt)
  add_test(NAME animation.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_animation.sh $<TARGET_FILE:rtrt> ${c})
  set_tests_properties(animation.${c} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 ENVIRONMENT "${RTRT_TEST_ENV}")
endforeach()
rtrt_test(test_cell CASES random_roots special_cases cubic_and_gradient box_max box_range)
# volumes render through the pool: ThreadSanitizer runs them too
rtrt_test(test_volume CASES sphere ramp macrocells mri mip mip_culling bricking_clip render in_scene non_finite mip_step iso_simd mip_simd mip_exact_simd tile_cull cellmask LABELS data threads)
# DVR, slices, colour maps, the orthographic camera (issue 14)
rtrt_test(test_dvr CASES beer_lambert early_termination skipping threads gradients simd packets entry wide16 slice colormaps ortho tf_files LABELS data threads)
# dvr.entry marches on the calling thread of a 1-thread context: ThreadSanitizer
# would spend 15 s on it and see no thread (release and ASan run it)
set_tests_properties(dvr.entry PROPERTIES LABELS data)
# wide16 exits 77 (skipped, saying why) where the CPU has no AVX-512
set_tests_properties(dvr.wide16 PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME dvr.cli COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_dvr.sh $<TARGET_FILE:rtrt> $<TARGET_FILE:png_diff>)
add_test(NAME mip_step.cli COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_mip_step.sh $<TARGET_FILE:rtrt>)
set_tests_properties(mip_step.cli PROPERTIES TIMEOUT 120 LABELS data ENVIRONMENT "${RTRT_TEST_ENV}")
set_tests_properties(dvr.cli PROPERTIES TIMEOUT 300 LABELS data ENVIRONMENT "${RTRT_TEST_ENV}")
rtrt_test(test_volume_load CASES raw nifti nrrd real_data malformed file_kinds LABELS data)
target_link_libraries(test_volume_load PRIVATE ${TEEM_LIB} ${NIFTI2_LIB} ${ZNZ_LIB}) # it writes NRRD and NIfTI files with teem and libnifti2; librtrt opens both itself
# true values, orientation, time series, wider types, NIfTI-2; DICOM when built with GDCM
set(RTRT_MEDICAL_CASES scale negative_scale orient oblique nifti_orient types series malformed)
if(GDCM_INCLUDE AND GDCM_MSFF_LIB AND CMAKE_CXX_COMPILER)
  list(APPEND RTRT_MEDICAL_CASES dicom)
endif()
rtrt_test(test_medical CASES ${RTRT_MEDICAL_CASES} LABELS threads)
target_link_libraries(test_medical PRIVATE ${TEEM_LIB} ${NIFTI2_LIB} ${ZNZ_LIB})
target_compile_definitions(test_medical PRIVATE RTRT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# bench/make_ct.c (the 1 GiB phantom of bench/big_volume.sh), small
add_executable(make_ct bench/make_ct.c)
target_link_libraries(make_ct PRIVATE m Threads::Threads)
add_test(NAME bench.make_ct COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_make_ct.sh $<TARGET_FILE:make_ct> $<TARGET_FILE:rtrt>)
set_tests_properties(bench.make_ct PROPERTIES TIMEOUT 300)
# bench/write_formats.c: the write time of each output format (README figures)
add_executable(write_formats bench/write_formats.c)
target_link_libraries(write_formats PRIVATE rtrt_core)
rtrt_test(test_sim CASES uniform one_expensive ramp overheads refuses dist)
# The JSON rtrt writes (valid for any path, values as asked) and reads back
# (plot and simulate refuse hostile or unmeasured files).
foreach(c paths plot simulate no_job_timing interrupt)
  add_test(NAME json.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_json.sh $<TARGET_FILE:rtrt> ${c})
  set_tests_properties(json.${c} PROPERTIES TIMEOUT 300 ENVIRONMENT "${RTRT_TEST_ENV}")
endforeach()

if(TARGET rtrt_view)
# The viewer under a virtual X server (Xvfb), driven with xdotool.
foreach(c room volume dvr frameless scripted scene_iso accel series)
  add_test(NAME view.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_view.sh $<TARGET_FILE:rtrt> $<TARGET_FILE:png_diff> ${c})
  # SDL, X11 and D-Bus keep allocations until exit (and unload libraries, so
  # LeakSanitizer cannot name them): leak checks are off for the viewer runs
  # only; address and undefined-behaviour checks stay on.
  # not RUN_SERIAL: each test has its own display (xvfb.sh), and the tests
  # mostly wait on key presses and frames, so two at a time, or beside the
  # other tests, take a core they would leave idle (3 of the 15 minutes)
  set_tests_properties(view.${c} PROPERTIES TIMEOUT 240 LABELS "view;threads"
    ENVIRONMENT "${RTRT_TEST_ENV};ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endforeach()
# the viewer's --json line parsed and checked (framed and frameless)
add_test(NAME json.view COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_json.sh $<TARGET_FILE:rtrt> view)
set_tests_properties(json.view PROPERTIES TIMEOUT 240 LABELS "view"
  ENVIRONMENT "${RTRT_TEST_ENV};ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endif()
rtrt_test(test_scene_file CASES full_scene errors mesh_formats library_defaults)
# the OBJ/PLY reader without assimp against assimp, bit for bit (src/io/mesh_fast.c)
rtrt_test(test_mesh_fast CASES same hostile declined normals)
# a 10 MB binary PLY read in pieces on two workers, against assimp
add_test(NAME mesh_fast.large COMMAND test_mesh_fast large)
set_tests_properties(mesh_fast.large PROPERTIES TIMEOUT 300 LABELS "threads")
add_test(NAME mesh_fast.knot COMMAND test_mesh_fast knot)
set_tests_properties(mesh_fast.knot PROPERTIES TIMEOUT 300 LABELS "slow")
target_compile_definitions(test_mesh_fast PRIVATE RTRT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(TARGET knot_mesh)
  add_dependencies(test_mesh_fast knot_mesh)
endif()
rtrt_test(test_shade CASES dielectric_energy schlick_vs_exact furnace glass spot_polished soft_shadows LABELS threads)
rtrt_test(test_texture CASES image_sampling procedural scene)
# Acceleration structures and eyelight: the cases that need Embree (both
# backends bit-identical across threads and schedules, and agreeing with
# each other) only where it was built; the rest everywhere.
# No libmpi either, but a rank of an mpirun job maps it (the MPI module).
# Its 2-rank runs (and install.install's) take the mpi tests' settings for
# Open MPI under LeakSanitizer: its allocations that live to exit suppressed,
# its components kept mapped so the leak reports can name them.
set(RTRT_MPI_LSAN_ENV "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tests/lsan_mpi.supp:fast_unwind_on_malloc=0"
  "OMPI_MCA_mca_base_component_disable_dlclose=1")
set(RTRT_STARTUP_EMBREE -)
set(RTRT_STARTUP_MPIRUN -)
if(embree_FOUND)
  set(RTRT_STARTUP_EMBREE embree)
endif()
if(MPI_C_FOUND AND RTRT_MPIEXEC)
  set(RTRT_STARTUP_MPIRUN ${RTRT_MPIEXEC})
endif()
add_test(NAME startup.lazy_libraries COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_startup.sh $<TARGET_FILE:rtrt>
  ${RTRT_STARTUP_EMBREE} ${RTRT_STARTUP_MPIRUN})
set_tests_properties(startup.lazy_libraries PROPERTIES ENVIRONMENT "${RTRT_MPI_LSAN_ENV}")
if(embree_FOUND)
  rtrt_test(test_embree CASES determinism agree eyelight scene_accel LABELS threads)
  target_compile_definitions(test_embree PRIVATE RTRT_TEST_HAVE_EMBREE=1)
else()
  rtrt_test(test_embree CASES eyelight scene_accel LABELS threads)
endif()

# Interrupts: SIGINT/SIGTERM cancel the frame, exit 130/143, no partial file.
# The release build must stop within 2 s; sanitizers slow each tile 5-20x.
if(RTRT_SANITIZE)
  set(RTRT_STOP_LIMIT 15000)
else()
  set(RTRT_STOP_LIMIT 2000)
endif()
set(RTRT_SIGNAL_CASES render load bench kill)
if(TARGET rtrt_view)
  list(APPEND RTRT_SIGNAL_CASES view)
endif()
foreach(c ${RTRT_SIGNAL_CASES})
  add_test(NAME signals.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_signals.sh $<TARGET_FILE:rtrt> ${c})
  set_tests_properties(signals.${c} PROPERTIES TIMEOUT 300 LABELS "threads" RUN_SERIAL TRUE
    ENVIRONMENT "${RTRT_TEST_ENV};RTRT_STOP_LIMIT_MS=${RTRT_STOP_LIMIT}")
endforeach()
rtrt_test(test_cancel CASES mid_frame progress LABELS threads)
rtrt_test(test_alloc_fail CASES aligned room scene_file volume volume_file LABELS data)
target_compile_definitions(test_alloc_fail PRIVATE RTRT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The mesh path: a missing texture (warning; --strict: error), node
# transforms composed by rtrt, and (label slow: minutes, not in the
# sanitizer suite) every model of Debian's assimp-testmodels rendered under
# a timeout: none may crash, hang, or be refused without a one-line message.
foreach(c missing_texture transforms polygons hostile suite)
  add_test(NAME models.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_models.sh $<TARGET_FILE:rtrt> ${c})
  set_tests_properties(models.${c} PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 ENVIRONMENT "${RTRT_TEST_ENV}")
endforeach()
set_tests_properties(models.suite PROPERTIES TIMEOUT 900 LABELS "slow")

# Hostile inputs to the tool (huge claims in tiny files, 64-bit overflowing
# dims, a 100000x100000 PNG header, 10^5 nested arrays, /dev/zero, a
# directory): each a one-line refusal within a time and memory bound.
add_test(NAME hostile.inputs COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_hostile.sh $<TARGET_FILE:rtrt>)
add_test(NAME medical.cli COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_medical_cli.sh $<TARGET_FILE:rtrt>)
set_tests_properties(hostile.inputs PROPERTIES TIMEOUT 300)
# Every shipped scene renders right after the build.
add_test(NAME scenes.all COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_scenes.sh $<TARGET_FILE:rtrt> $<TARGET_FILE:png_diff> ${CMAKE_SOURCE_DIR}/scenes)
set_tests_properties(scenes.all PROPERTIES TIMEOUT 600 ENVIRONMENT "${RTRT_TEST_ENV}")

# The layer rule of docs/ARCHITECTURE.md on every include of src/ and app/.
add_test(NAME layers.includes COMMAND sh ${CMAKE_SOURCE_DIR}/scripts/check_layers.sh ${CMAKE_SOURCE_DIR})

# The library as a package (cmake/library.cmake): librtrt.so exports exactly
# rtrt.h's functions; installed into a temporary prefix, a program outside
# the tree builds with pkg-config and with find_package(rtrt) and renders
# what the installed tool renders; the man page and the bash completion
# carry every option of --help.
rtrt_test(test_version CASES header_versions desc_read value_structs)
add_test(NAME abi.exports COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_abi.sh $<TARGET_FILE:rtrt_shared>
  ${CMAKE_SOURCE_DIR}/include/rtrt.h ${CMAKE_C_COMPILER})
if(RTRT_SANITIZE)
  set(RTRT_EMBED_CFLAGS "-fsanitize=${RTRT_SANITIZE}")
endif()

# The Python module (python/rtrt) with pytest: the MRI from a numpy array is
# the tool's image bit for bit, memory orders and strides change nothing,
# errors are exceptions with the library's message. It needs a python3 with
# numpy and pytest (Debian python3-numpy python3-pytest: /usr/bin/python3,
# which a python3 earlier on PATH may lack).
set(RTRT_PYTEST_PYTHON "")
foreach(py ${Python3_EXECUTABLE} /usr/bin/python3)
  if(NOT RTRT_PYTEST_PYTHON AND EXISTS "${py}")
    execute_process(COMMAND ${py} -c "import numpy, pytest" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
    if(_rc EQUAL 0)
      set(RTRT_PYTEST_PYTHON ${py})
    endif()
  endif()
endforeach()
if(RTRT_PYTEST_PYTHON)
  set(RTRT_PY_ENV "RTRT_LIBRARY=$<TARGET_FILE:rtrt_shared>;RTRT_TOOL=$<TARGET_FILE:rtrt>;RTRT_MRI_FILE=${RTRT_MRI_FILE}"
    "PYTHONPATH=${CMAKE_SOURCE_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
  if(RTRT_SANITIZE MATCHES "address")
    # python itself is not built with ASan: its runtime must be loaded first
    execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE RTRT_LIBASAN
      OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND RTRT_PY_ENV "LD_PRELOAD=${RTRT_LIBASAN}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
  add_test(NAME python.module COMMAND ${RTRT_PYTEST_PYTHON} -m pytest -q -p no:cacheprovider
    ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(python.module PROPERTIES TIMEOUT 300 LABELS "data" ENVIRONMENT "${RTRT_PY_ENV}")
  set(RTRT_INSTALL_PY_ENV "RTRT_PYTHON=${RTRT_PYTEST_PYTHON}" "RTRT_PYTHON_PRELOAD=${RTRT_LIBASAN}")
else()
  message(WARNING "no python3 with numpy and pytest (Debian: python3-numpy python3-pytest): the Python tests are skipped")
endif()
foreach(c install docs)
  add_test(NAME install.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${c})
  set_tests_properties(install.${c} PROPERTIES TIMEOUT 300
    ENVIRONMENT "EMBED_CFLAGS=${RTRT_EMBED_CFLAGS};${RTRT_INSTALL_PY_ENV};${RTRT_MPI_LSAN_ENV}")
endforeach()
# the man page and completion are the same text in every build: checked once (release)
set_tests_properties(install.docs PROPERTIES LABELS "slow")

# Under mpirun (built with MPI and mpirun found): images identical to one
# process on 2 and 3 ranks, each tile once across ranks, a rank that cannot
# open its input or is killed mid-frame ends the job. Label "mpi"; run under
# AddressSanitizer too (Open MPI's own allocations that live to exit are
# suppressed by tests/lsan_mpi.supp) and two under ThreadSanitizer (Open
# MPI's uninstrumented internal locking suppressed by tests/tsan_mpi.supp).
if(MPI_C_FOUND AND RTRT_MPIEXEC)
  foreach(c room room_variants area_spp4 mri tiles_once aov_linear open_fails killed simulate)
    add_test(NAME mpi.${c} COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_mpi.sh $<TARGET_FILE:rtrt> ${RTRT_MPIEXEC} ${c})
    set(labels "mpi")
    if(c STREQUAL "room_variants" OR c STREQUAL "area_spp4")
      # release only: under ASan (full unwinding for the Open MPI suppressions) they take minutes
      set(labels "mpi;slow")
    elseif(c STREQUAL "mri" OR c STREQUAL "simulate" OR c STREQUAL "open_fails" OR c STREQUAL "killed" OR
           c STREQUAL "aov_linear")
      # release only: the ASan suite keeps room and tiles_once (the driver's
      # claims, puts and barrier), which cover the code these add nothing to
      # but their inputs and exits, at 15-30 s each of ranks run one test at a time
      # (aov_linear: 90 s under ASan; its AOV and sum windows are the same
      # transfers as the RGBA8 ones)
      set(labels "mpi;slow")
    elseif(c STREQUAL "room" OR c STREQUAL "tiles_once")
      set(labels "mpi;threads") # the workers' claims and puts under the MPI mutex, under TSan too
    endif()
    set_tests_properties(mpi.${c} PROPERTIES TIMEOUT 300 LABELS "${labels}" RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "${RTRT_TEST_ENV};LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tests/lsan_mpi.supp:fast_unwind_on_malloc=0;OMPI_MCA_mca_base_component_disable_dlclose=1;TSAN_OPTIONS=halt_on_error=1:suppressions=${CMAKE_SOURCE_DIR}/tests/tsan_mpi.supp")
  endforeach()
  if(TARGET rtrt_view)
    # the viewer under mpirun on a virtual X server: rank 0's window shows the
    # single-process image after the same keys; Escape ends every rank (leak
    # checks off as for the other viewer tests: SDL and X11 keep theirs to exit)
    add_test(NAME mpi.view COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_mpi.sh $<TARGET_FILE:rtrt> ${RTRT_MPIEXEC} view)
    # 18 s in release, 53 s under ASan: release only (slow), like the other
    # whole-program mpi cases
    set_tests_properties(mpi.view PROPERTIES TIMEOUT 300 LABELS "mpi;view;slow" RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "${RTRT_TEST_ENV};ASAN_OPTIONS=detect_leaks=0:abort_on_error=1;OMPI_MCA_mca_base_component_disable_dlclose=1;TSAN_OPTIONS=halt_on_error=1:suppressions=${CMAKE_SOURCE_DIR}/tests/tsan_mpi.supp")
  endif()
elseif(MPI_C_FOUND)
  message(WARNING "MPI found but no mpirun (Debian: openmpi-bin): the mpi tests are not registered")
endif()
