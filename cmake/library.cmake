# library.cmake — librtrt.so, the library other programs link, and the
# install rules (library, header, tool, viewer module, pkg-config and CMake
# package files, man page, bash completion, the Python module).
#
# librtrt.so is the whole of the static rtrt_core (every source anyone adds
# to rtrt_core lands in it, with rtrt_core's compile definitions), exporting
# only the functions named rtrt_* (src/librtrt.map), which are the public
# API of include/rtrt.h (ctest abi.exports checks that the two agree). The
# unit tests keep linking rtrt_core: they call internal functions. The tool
# and the viewer module link the shared library, through RPATH in the build
# tree and $ORIGIN-relative paths after install.
include(GNUInstallDirs)

# The version is the header's (RTRT_VERSION_* in include/rtrt.h): one place.
file(STRINGS ${CMAKE_SOURCE_DIR}/include/rtrt.h RTRT_VERSION_LINES REGEX "^#define RTRT_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(part MAJOR MINOR PATCH)
  string(REGEX MATCH "RTRT_VERSION_${part} ([0-9]+)" _m "${RTRT_VERSION_LINES}")
  set(RTRT_VERSION_${part} ${CMAKE_MATCH_1})
endforeach()
set(RTRT_VERSION "${RTRT_VERSION_MAJOR}.${RTRT_VERSION_MINOR}.${RTRT_VERSION_PATCH}")
message(STATUS "rtrt ${RTRT_VERSION}")

# add_library needs one source of its own: an empty unit (the code is rtrt_core's)
file(WRITE ${CMAKE_BINARY_DIR}/librtrt_unit.c "/* librtrt.so is librtrt_core.a, whole (cmake/library.cmake) */\nextern int rtrt_unit_;\n")
add_library(rtrt_shared SHARED ${CMAKE_BINARY_DIR}/librtrt_unit.c)
target_link_libraries(rtrt_shared PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,rtrt_core>")
target_include_directories(rtrt_shared PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(rtrt_shared PROPERTIES OUTPUT_NAME rtrt EXPORT_NAME rtrt
  VERSION ${RTRT_VERSION} SOVERSION ${RTRT_VERSION_MAJOR}
  LINK_DEPENDS ${CMAKE_SOURCE_DIR}/src/librtrt.map)
# only rtrt_* leaves the library; calls inside it bind inside it (no PLT
# detour through an exported name, no interposition of its internals)
target_link_options(rtrt_shared PRIVATE -Wl,--version-script=${CMAKE_SOURCE_DIR}/src/librtrt.map
  -Wl,-Bsymbolic-functions -Wl,--no-undefined)

# the tool and the module find librtrt.so.N beside them after install
file(RELATIVE_PATH RTRT_BIN_TO_LIB /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
set(RTRT_VIEW_DIR ${CMAKE_INSTALL_LIBDIR}/rtrt)
file(RELATIVE_PATH RTRT_BIN_TO_VIEW /${CMAKE_INSTALL_BINDIR} /${RTRT_VIEW_DIR})
set_target_properties(rtrt PROPERTIES INSTALL_RPATH "$ORIGIN/${RTRT_BIN_TO_LIB}")
target_compile_definitions(rtrt PRIVATE RTRT_VIEW_MODULE_DIR="${RTRT_BIN_TO_VIEW}")
if(TARGET rtrt_view)
  set_target_properties(rtrt_view PROPERTIES INSTALL_RPATH "$ORIGIN/..")
endif()

# ---- generated documents: the man page and the completion, from the option table ----
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/rtrt.1
  COMMAND rtrt --man > ${CMAKE_BINARY_DIR}/rtrt.1.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${CMAKE_BINARY_DIR}/rtrt.1.tmp ${CMAKE_BINARY_DIR}/rtrt.1
  DEPENDS rtrt COMMENT "Generating rtrt.1 from the option table")
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/rtrt.bash-completion
  COMMAND rtrt --bash-completion > ${CMAKE_BINARY_DIR}/rtrt.bash-completion.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${CMAKE_BINARY_DIR}/rtrt.bash-completion.tmp ${CMAKE_BINARY_DIR}/rtrt.bash-completion
  DEPENDS rtrt COMMENT "Generating the bash completion from the option table")
add_custom_target(rtrt_docs ALL DEPENDS ${CMAKE_BINARY_DIR}/rtrt.1 ${CMAKE_BINARY_DIR}/rtrt.bash-completion)

# ---- pkg-config and CMake package files ----
file(RELATIVE_PATH RTRT_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
configure_file(${CMAKE_SOURCE_DIR}/cmake/rtrt.pc.in ${CMAKE_BINARY_DIR}/rtrt.pc @ONLY)
include(CMakePackageConfigHelpers)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/rtrtConfigVersion.cmake
  VERSION ${RTRT_VERSION} COMPATIBILITY SameMajorVersion)

# ---- install ----
install(TARGETS rtrt_shared EXPORT rtrtTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_SOURCE_DIR}/include/rtrt.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS rtrt RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET rtrt_dicom)
  install(TARGETS rtrt_dicom LIBRARY DESTINATION ${RTRT_VIEW_DIR})
endif()
if(TARGET rtrt_mpi)
  install(TARGETS rtrt_mpi LIBRARY DESTINATION ${RTRT_VIEW_DIR})
endif()
if(TARGET rtrt_view)
  install(TARGETS rtrt_view LIBRARY DESTINATION ${RTRT_VIEW_DIR})
endif()
install(FILES ${CMAKE_BINARY_DIR}/rtrt.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(EXPORT rtrtTargets NAMESPACE rtrt:: FILE rtrtTargets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtrt)
install(FILES ${CMAKE_SOURCE_DIR}/cmake/rtrtConfig.cmake ${CMAKE_BINARY_DIR}/rtrtConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtrt)
install(FILES ${CMAKE_BINARY_DIR}/rtrt.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${CMAKE_BINARY_DIR}/rtrt.bash-completion DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
  RENAME rtrt)
# the Python module, told where the library is relative to itself
set(RTRT_PY_DIR lib/python3/dist-packages/rtrt)
file(RELATIVE_PATH RTRT_PY_TO_LIB /${RTRT_PY_DIR} /${CMAKE_INSTALL_LIBDIR})
file(WRITE ${CMAKE_BINARY_DIR}/rtrt_py_libdir.py
  "# generated at install (cmake/library.cmake): librtrt's folder, relative to this package\nLIBDIR = \"${RTRT_PY_TO_LIB}\"\nSONAME = \"librtrt.so.${RTRT_VERSION_MAJOR}\"\n")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/python/rtrt DESTINATION lib/python3/dist-packages
  FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(FILES ${CMAKE_BINARY_DIR}/rtrt_py_libdir.py DESTINATION ${RTRT_PY_DIR} RENAME _libdir.py)
