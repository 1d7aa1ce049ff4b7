# rtrtConfig.cmake — find_package(rtrt) gives the imported target rtrt::rtrt
# (librtrt.so and include/rtrt.h). The library's own dependencies are
# private to it (librtrt.so records them), so the target needs nothing else.
include(${CMAKE_CURRENT_LIST_DIR}/rtrtTargets.cmake)
