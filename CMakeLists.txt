cmake_minimum_required(VERSION 3.16)
project(rtrt C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_C_FLAGS_RELEASE "-O3 -g -DNDEBUG")
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

set(RTRT_SANITIZE "" CACHE STRING "sanitizers: address,undefined or thread")
# zero means "default" in rtrt's descriptors: leaving trailing fields out is the style
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers -fno-math-errno)
add_compile_definitions(_GNU_SOURCE)
if(RTRT_SANITIZE)
  add_compile_options(-fsanitize=${RTRT_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${RTRT_SANITIZE})
endif()

find_package(Threads REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
# libnifti2 (Debian libnifti2-dev) reads NIfTI-1 and NIfTI-2 through one API
find_library(NIFTI2_LIB nifti2 REQUIRED)
find_path(NIFTI_INCLUDE nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(ZNZ_LIB znz REQUIRED)
find_library(TEEM_LIB teem PATHS /usr/lib REQUIRED)
find_library(MATH_LIB m REQUIRED)
find_library(CJSON_LIB cjson REQUIRED)
find_library(ASSIMP_LIB assimp REQUIRED)
find_library(YAML_LIB yaml REQUIRED)
find_library(STB_LIB stb REQUIRED)
find_path(CJSON_INCLUDE cjson/cJSON.h REQUIRED)

add_library(rtrt_core STATIC
  src/core/memory.c src/core/lazy_lib.c src/core/code_pages.c src/par/context.c
  src/par/barrier.c src/par/barrier_bench.c src/par/jobqueue.c src/par/pool.c src/par/parallel_for.c
  src/accel/bvh_build.c src/accel/bvh4.c src/accel/bvh8.c
  src/scene/scene.c src/scene/scene_query.c src/scene/scene_trace.c src/scene/scene_trace8.c src/scene/scene_trace8_packet.c src/scene/default_scene.c src/scene/texture.c src/scene/scene_warm.c
  src/render/camera.c src/render/framebuffer.c src/render/shade.c src/render/srgb.c src/render/frame_state.c
  src/render/tile_kernel.c src/render/tile_cull.c src/render/tile_frustum.c src/render/camera_rays8.c src/render/shade_packet.c src/render/renderer.c src/render/frameless.c
  src/volume/volume.c src/volume/volume_create.c src/volume/macrocell.c src/volume/volume_cull.c src/volume/volume_cellmask.c src/volume/cell.c src/volume/volume_trace.c src/volume/volume_iso.c src/volume/volume_iso_avx2.c src/volume/volume_mip.c
  src/volume/transfer_function.c src/volume/colormap.c src/volume/volume_dvr.c src/volume/volume_dvr8.c src/volume/volume_dvr16.c src/volume/volume_mip8.c src/volume/volume_slice.c
  src/scene/scene_dvr.c src/render/shade_dvr.c src/io/tf_load.c
  src/io/image_write.c src/io/image_exr.c src/io/file_kind.c src/io/volume_load.c src/io/volume_by_kind.c src/io/volume_nifti.c src/io/volume_nrrd.c src/io/volume_dicom.c src/io/mesh_load.c src/io/mesh_precheck.c src/io/mesh_polygon.c src/io/mesh_fast.c src/io/module_load.c
  src/io/yaml_doc.c src/io/yaml_read.c src/io/scene_load.c
  src/sim/schedule_sim.c src/sim/sim_measure.c)
set_target_properties(rtrt_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(rtrt_core PUBLIC include)
target_include_directories(rtrt_core PRIVATE ${NIFTI_INCLUDE} ${CJSON_INCLUDE})
# The 8-wide BVH traversal is AVX2 code (scene_trace8.c, and the packets of
# scene_trace8_packet.c with their rays from camera_rays8.c), built with -mavx2 (and
# without -mfma: fused multiply-adds would round the box and triangle tests
# differently from the 4-wide SSE path, and the two must find the same
# nearest hits). Nothing else is built for AVX2 (no -march=native): the
# scene picks the 8-wide path at commit only when the CPU reports AVX2.
include(CheckCCompilerFlag)
check_c_compiler_flag(-mavx2 RTRT_CC_AVX2)
if(RTRT_CC_AVX2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  # the 8-samples-at-a-time DVR march, the 8-ray packets and the isosurface walk's and the sampled MIP's AVX2 builds likewise (they must round as the scalar code does)
  set_source_files_properties(src/scene/scene_trace8.c src/scene/scene_trace8_packet.c src/render/camera_rays8.c src/render/shade_packet.c src/render/tile_frustum.c src/volume/volume_dvr8.c src/volume/volume_iso_avx2.c src/volume/volume_mip8.c PROPERTIES COMPILE_OPTIONS "-mavx2;-mno-fma;-ffp-contract=off")
  target_compile_definitions(rtrt_core PUBLIC RTRT_HAVE_AVX2) # public: the tests ask which path to expect
  message(STATUS "AVX2: the 8-wide BVH traversal is built (picked at run time on CPUs with AVX2)")
  # the DVR march of 16 rays side by side (AVX-512 F + DQ), picked at run time where the CPU has it
  check_c_compiler_flag("-mavx512f -mavx512dq" RTRT_CC_AVX512)
  if(RTRT_CC_AVX512)
    set_source_files_properties(src/volume/volume_dvr16.c PROPERTIES COMPILE_OPTIONS "-mavx2;-mavx512f;-mavx512dq;-mno-fma;-ffp-contract=off")
    target_compile_definitions(rtrt_core PUBLIC RTRT_HAVE_AVX512)
    message(STATUS "AVX-512: the 16-ray DVR march is built (picked at run time on CPUs with AVX-512 F and DQ)")
  endif()
else()
  message(STATUS "no AVX2 compiler flag: only the 4-wide SSE BVH traversal is built")
endif()
target_link_libraries(rtrt_core PUBLIC ZLIB::ZLIB ${YAML_LIB} ${CJSON_LIB}
  Threads::Threads ${MATH_LIB} ${CMAKE_DL_LIBS})
# teem is not linked either: src/io/volume_nrrd.c opens it by its SONAME
# (read from the library: Debian's libteem.so.1.12.0 is libteem.so.2) on
# the first NRRD file, as mapping it and libbz2 cost every process ~3 ms
# rtrt_soname(VAR LIB FALLBACK): the SONAME recorded in the library LIB
function(rtrt_soname var lib fallback)
  execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${lib} OUTPUT_VARIABLE dump ERROR_QUIET)
  string(REGEX MATCH "SONAME +([^ \n]+)" _m "${dump}")
  if(CMAKE_MATCH_1)
    set(${var} "${CMAKE_MATCH_1}" PARENT_SCOPE)
  else()
    set(${var} "${fallback}" PARENT_SCOPE)
  endif()
endfunction()
rtrt_soname(RTRT_TEEM_SONAME ${TEEM_LIB} libteem.so.2)
message(STATUS "teem: loaded at run time as ${RTRT_TEEM_SONAME}")
# and libnifti2 (with its libznz): src/io/volume_nifti.c, on the first NIfTI file
rtrt_soname(RTRT_NIFTI2_SONAME ${NIFTI2_LIB} libnifti2.so.2)
target_compile_definitions(rtrt_core PRIVATE RTRT_NIFTI2_SONAME="${RTRT_NIFTI2_SONAME}")
target_compile_definitions(rtrt_core PRIVATE RTRT_TEEM_SONAME="${RTRT_TEEM_SONAME}")
# libpng neither: src/io/image_write.c opens it on the first 16-bit PNG
# (8-bit ones are written with zlib alone), as every process mapped it
rtrt_soname(RTRT_PNG_SONAME ${PNG_LIBRARY_RELEASE} libpng16.so.16)
target_compile_definitions(rtrt_core PRIVATE RTRT_PNG_SONAME="${RTRT_PNG_SONAME}")
target_include_directories(rtrt_core PRIVATE ${PNG_INCLUDE_DIRS})
# and stb_image: src/scene/texture.c, on the first image texture
rtrt_soname(RTRT_STB_SONAME ${STB_LIB} libstb.so.0)
target_compile_definitions(rtrt_core PRIVATE RTRT_STB_SONAME="${RTRT_STB_SONAME}")
# assimp is not linked: src/io/mesh_load.c opens it by its SONAME on the
# first file that needs it (plain OBJ and PLY never do), as its start-up
# costs every process 11 ms of CPU otherwise
get_filename_component(ASSIMP_REAL ${ASSIMP_LIB} REALPATH)
get_filename_component(ASSIMP_REAL ${ASSIMP_REAL} NAME)
string(REGEX MATCH "^.*\\.so\\.[0-9]+" RTRT_ASSIMP_SONAME "${ASSIMP_REAL}")
if(NOT RTRT_ASSIMP_SONAME)
  set(RTRT_ASSIMP_SONAME libassimp.so.5)
endif()
message(STATUS "assimp: loaded at run time as ${RTRT_ASSIMP_SONAME}")
target_compile_definitions(rtrt_core PRIVATE RTRT_ASSIMP_SONAME="${RTRT_ASSIMP_SONAME}")

# GDCM (Debian: libgdcm-dev) is optional: with it, DICOM series load
# through a small C++ shim (src/io/volume_dicom.cpp behind dicom_shim.h), and
# C++ is enabled for that file only; without it a DICOM input gets "built
# without DICOM support".
# (found by header and libraries: GDCM's CMake package lists tools that
# Debian ships in another package and warns about each)
find_path(GDCM_INCLUDE gdcmImageReader.h PATH_SUFFIXES gdcm-3.0)
find_library(GDCM_MSFF_LIB gdcmMSFF)
find_library(GDCM_DSED_LIB gdcmDSED)
find_library(GDCM_COMMON_LIB gdcmCommon)
# (not in the libFuzzer build: its harnesses cover no DICOM, and clang's
# fuzzer link would meet a C++ object from another compiler)
include(CheckLanguage)
if(RTRT_FUZZ)
  set(GDCM_INCLUDE GDCM_INCLUDE-NOTFOUND)
endif()
if(GDCM_INCLUDE AND GDCM_MSFF_LIB AND GDCM_DSED_LIB AND GDCM_COMMON_LIB)
  check_language(CXX)
endif()
if(GDCM_INCLUDE AND GDCM_MSFF_LIB AND GDCM_DSED_LIB AND GDCM_COMMON_LIB AND CMAKE_CXX_COMPILER)
  enable_language(CXX)
  set(CMAKE_CXX_STANDARD 11)
  set(CMAKE_CXX_FLAGS_RELEASE "-O2 -g -DNDEBUG")
  message(STATUS "GDCM (${GDCM_INCLUDE}): DICOM series are read")
  # The shim is a module, rtrt_dicom.so, that volume_dicom.c loads on the
  # first DICOM input: GDCM's libraries build their dictionaries in static
  # constructors, 60 ms of CPU at every start of every process linking them
  # (three fifths of `rtrt --version`), so nothing else links them.
  add_library(rtrt_dicom MODULE src/io/volume_dicom.cpp)
  set_target_properties(rtrt_dicom PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  target_include_directories(rtrt_dicom PRIVATE ${GDCM_INCLUDE})
  target_link_libraries(rtrt_dicom PRIVATE ${GDCM_MSFF_LIB} ${GDCM_DSED_LIB} ${GDCM_COMMON_LIB})
  target_compile_definitions(rtrt_core PRIVATE RTRT_HAVE_GDCM=1)
  target_link_libraries(rtrt_core PUBLIC ${CMAKE_DL_LIBS})
  add_dependencies(rtrt_core rtrt_dicom)
else()
  message(STATUS "GDCM or a C++ compiler not found (Debian: libgdcm-dev, g++): building without DICOM support")
endif()

# Embree 3 (Debian: libembree-dev) is optional: with it, `--accel embree`
# traces through Embree (src/accel/embree_scene.c, glue in
# src/scene/scene_embree.c); without it rtrt builds as before and says the
# backend is unavailable.
find_package(embree 3 QUIET)
if(embree_FOUND)
  message(STATUS "Embree ${embree_VERSION}: the embree backend is built")
  target_sources(rtrt_core PRIVATE src/accel/embree_scene.c src/scene/scene_embree.c)
  target_compile_definitions(rtrt_core PRIVATE RTRT_HAVE_EMBREE=1)
  # not linked: src/accel/embree_scene.c opens libembree3 by its SONAME on
  # the first embree scene, so the processes that never ask for it (all but
  # `--accel embree`) skip its and TBB's relocations and constructors
  get_target_property(RTRT_EMBREE_INCLUDE embree INTERFACE_INCLUDE_DIRECTORIES)
  target_include_directories(rtrt_core PRIVATE ${RTRT_EMBREE_INCLUDE})
  set(RTRT_EMBREE_SONAME libembree3.so.3)
  foreach(cfg NONE RELEASE RELWITHDEBINFO NOCONFIG)
    get_target_property(soname embree IMPORTED_SONAME_${cfg})
    if(soname)
      set(RTRT_EMBREE_SONAME ${soname})
      break()
    endif()
  endforeach()
  message(STATUS "Embree: loaded at run time as ${RTRT_EMBREE_SONAME}")
  target_compile_definitions(rtrt_core PRIVATE RTRT_EMBREE_SONAME="${RTRT_EMBREE_SONAME}")
else()
  message(STATUS "Embree 3 not found (Debian: libembree-dev): building without the embree backend")
endif()

# OpenEXR output (-o out.exr) goes through OpenEXR's C API, OpenEXRCore
# (Debian: libopenexr-dev, 3.x); optional: without it (or with
# -DRTRT_OPENEXR=OFF) rtrt writes PNG/PPM and says that EXR needs it.
option(RTRT_OPENEXR "write OpenEXR through OpenEXRCore when it is found" ON)
if(RTRT_OPENEXR)
  find_path(OPENEXR_INCLUDE openexr.h PATH_SUFFIXES OpenEXR)
  find_library(OPENEXRCORE_LIB NAMES OpenEXRCore OpenEXRCore-3_1 OpenEXRCore-3_2)
endif()
set(RTRT_HAVE_OPENEXR OFF)
if(RTRT_OPENEXR AND OPENEXR_INCLUDE AND OPENEXRCORE_LIB)
  set(RTRT_HAVE_OPENEXR ON)
  message(STATUS "OpenEXRCore (${OPENEXRCORE_LIB}): EXR output is built")
  target_include_directories(rtrt_core PRIVATE ${OPENEXR_INCLUDE})
  # not linked: src/io/image_exr.c opens it by its SONAME on the first EXR
  rtrt_soname(RTRT_OPENEXR_SONAME ${OPENEXRCORE_LIB} libOpenEXRCore-3_1.so.30)
  target_compile_definitions(rtrt_core PRIVATE RTRT_HAVE_OPENEXR=1 RTRT_OPENEXR_SONAME="${RTRT_OPENEXR_SONAME}")
elseif(RTRT_OPENEXR)
  message(STATUS "OpenEXRCore not found (Debian: libopenexr-dev): building without EXR output")
else()
  message(STATUS "RTRT_OPENEXR=OFF: building without EXR output")
endif()

# MPI (Debian: libopenmpi-dev) is optional: with it, rtrt run under mpirun
# renders each frame on all ranks (src/dist/dist.c); without it, or run
# without mpirun, there is one rank (src/dist/dist_stub.c, dist_lazy.c).
# The driver is a module, rtrt_mpi.so, that dist_lazy.c opens only in a
# rank of a job of two or more: librtrt and rtrt link no libmpi, whose
# start-up (Open MPI and the dozen libraries under it) every plain run paid.
# The module takes the library's internals through a table
# (src/dist/dist_module.h), so it is built with rtrt_core's definitions
# and include paths (the same struct layouts) but links none of its code.
target_sources(rtrt_core PRIVATE src/dist/dist_names.c)
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  message(STATUS "MPI ${MPI_C_VERSION}: distributed rendering is built (module rtrt_mpi.so)")
  target_sources(rtrt_core PRIVATE src/dist/dist_lazy.c)
  target_compile_definitions(rtrt_core PUBLIC RTRT_HAVE_MPI=1)
  add_library(rtrt_mpi MODULE src/dist/dist.c)
  set_target_properties(rtrt_mpi PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden POSITION_INDEPENDENT_CODE ON)
  target_compile_definitions(rtrt_mpi PRIVATE $<TARGET_PROPERTY:rtrt_core,COMPILE_DEFINITIONS>)
  target_include_directories(rtrt_mpi PRIVATE $<TARGET_PROPERTY:rtrt_core,INCLUDE_DIRECTORIES>)
  target_link_libraries(rtrt_mpi PRIVATE MPI::MPI_C Threads::Threads)
  if(NOT RTRT_SANITIZE)
    # every symbol resolved at link time: an internal called directly
    # rather than through the table fails here, not at the first mpirun
    target_link_options(rtrt_mpi PRIVATE -Wl,-z,defs)
  endif()
  add_dependencies(rtrt_core rtrt_mpi) # built whenever the library is, as rtrt_dicom.so
  find_program(RTRT_MPIEXEC NAMES mpirun mpiexec)
else()
  message(STATUS "MPI not found (Debian: libopenmpi-dev): building without distributed rendering")
  target_sources(rtrt_core PRIVATE src/dist/dist_stub.c)
endif()
# where io_module_open looks last: this build tree's modules
target_compile_definitions(rtrt_core PRIVATE RTRT_BUILD_MODULE_DIR="${CMAKE_BINARY_DIR}")

add_executable(rtrt app/main.c app/options.c app/setup.c app/cmd_render.c app/oneshot.c app/cmd_bench.c
  app/cmd_bench_barrier.c app/cmd_info.c app/cmd_simulate.c app/cmd_plot.c app/json_file.c app/cmd_view.c app/interrupt.c app/cli_dist.c)
target_include_directories(rtrt PRIVATE ${CJSON_INCLUDE})
# the tool links librtrt.so (cmake/library.cmake), as any program would
target_link_libraries(rtrt PRIVATE rtrt_shared ${CJSON_LIB} ${CMAKE_DL_LIBS} ${MATH_LIB})
target_sources(rtrt PRIVATE app/json_out.c app/cmd_doc.c app/output.c app/animation.c app/progress.c)

# The viewer: a module that rtrt loads on `rtrt view`, the only code that
# links SDL. It carries its own copy of the option and set-up code.
# SDL2 is optional: without it there is no viewer module, and `rtrt view`
# says so (the other commands never load it).
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(SDL2 IMPORTED_TARGET sdl2 SDL2_ttf)
endif()
if(SDL2_FOUND)
  add_library(rtrt_view MODULE app/view/viewer.c app/options.c app/setup.c app/interrupt.c app/progress.c)
  set_target_properties(rtrt_view PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden)
  target_link_libraries(rtrt_view PRIVATE rtrt_shared PkgConfig::SDL2 ${MATH_LIB})
  target_link_options(rtrt_view PRIVATE -Wl,-Bsymbolic)
  # its --json output is built with cJSON, as the tool's is
  target_sources(rtrt_view PRIVATE app/json_out.c)
  target_include_directories(rtrt_view PRIVATE ${CJSON_INCLUDE})
  target_link_libraries(rtrt_view PRIVATE ${CJSON_LIB})
else()
  message(WARNING "SDL2 or SDL2_ttf not found (Debian: libsdl2-dev libsdl2-ttf-dev): building without the viewer module")
endif()

# The large-mesh scene's 1,048,576-triangle knot is generated, not shipped
# (26 MB): every build makes it, so the shipped scenes work right after it.
set(RTRT_KNOT ${CMAKE_SOURCE_DIR}/scenes/meshes/knot-1m.ply)
string(MD5 RTRT_BUILD_TAG "${CMAKE_BINARY_DIR}") # build trees side by side never share a temporary
set(RTRT_KNOT_TMP ${RTRT_KNOT}.tmp-${RTRT_BUILD_TAG})
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_custom_command(OUTPUT ${RTRT_KNOT}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/trefoil_mesh.py ${RTRT_KNOT_TMP} 4096 128
    COMMAND ${CMAKE_COMMAND} -E rename ${RTRT_KNOT_TMP} ${RTRT_KNOT}
    DEPENDS ${CMAKE_SOURCE_DIR}/scripts/trefoil_mesh.py
    COMMENT "Generating scenes/meshes/knot-1m.ply (the large-mesh scene's 1M triangles)")
  add_custom_target(knot_mesh ALL DEPENDS ${RTRT_KNOT})
else()
  message(WARNING "python3 not found: scenes/large-mesh.json needs scenes/meshes/knot-1m.ply (python3 scripts/trefoil_mesh.py scenes/meshes/knot-1m.ply 4096 128)")
endif()

# librtrt.so, the install rules, the man page, pkg-config and CMake package files
include(cmake/library.cmake)

enable_testing()
include(tests/tests.cmake)
include(tests/fuzz/fuzz.cmake)
