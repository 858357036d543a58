# Install and packaging (included at the end of the top-level CMakeLists.txt):
#   bin/morph-*                                  the tools (installed by the top-level file)
#   lib/libmorphpack.a, lib/libmorphpack_formats.a
#   include/morphpack/...                        public headers of lib/ and formats/
#   lib/cmake/morphpack/                         find_package(morphpack): morphpack::morphpack,
#                                                morphpack::formats, morphpack::morph-<tool>
#   lib/pkgconfig/morphpack.pc                   pkg-config --cflags --libs morphpack
#   share/man/man1/morph-*.1                     man pages made from docs/tools/*.md
# `cmake --install BUILD --prefix DIR` relocates all of it; `cpack -G TGZ` in BUILD makes an archive.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(MORPHPACK_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/morphpack)

set_target_properties(morphpack_formats PROPERTIES EXPORT_NAME formats)
install(TARGETS morphpack morphpack_formats EXPORT morphpackTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY lib/include/ formats/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h")
install(EXPORT morphpackTargets NAMESPACE morphpack:: DESTINATION ${MORPHPACK_CMAKE_DIR})
# The tools as imported executables (morphpack::morph-diff, ...), for add_custom_command in
# consumers' builds. The same files the top-level install(TARGETS ... RUNTIME) puts in bin.
install(TARGETS ${MORPHPACK_TOOLS} EXPORT morphpackToolTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT morphpackToolTargets NAMESPACE morphpack:: DESTINATION ${MORPHPACK_CMAKE_DIR})

configure_package_config_file(cmake/morphpackConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/morphpackConfig.cmake
  INSTALL_DESTINATION ${MORPHPACK_CMAKE_DIR}
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR)
# 0.x: a new minor version may change the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/morphpackConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/morphpackConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/morphpackConfigVersion.cmake
        DESTINATION ${MORPHPACK_CMAKE_DIR})

# pkg-config: the prefix is found from the .pc file's own place, so the install relocates.
file(RELATIVE_PATH MORPHPACK_PC_RELATIVE_PREFIX /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
configure_file(cmake/morphpack.pc.in ${CMAKE_CURRENT_BINARY_DIR}/morphpack.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/morphpack.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# Man pages: one roff page per docs/tools/*.md, made at build time by scripts/make-man.py.
option(MORPHPACK_MAN "Build and install man pages from docs/tools/*.md (needs python3)" ON)
if(MORPHPACK_MAN)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  file(GLOB MORPHPACK_TOOL_PAGES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/docs/tools/morph-*.md)
  set(MORPHPACK_MAN_PAGES "")
  foreach(page ${MORPHPACK_TOOL_PAGES})
    get_filename_component(stem ${page} NAME_WE)
    set(man ${CMAKE_CURRENT_BINARY_DIR}/man/man1/${stem}.1)
    add_custom_command(OUTPUT ${man}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/make-man.py
              --version ${PROJECT_VERSION} -o ${CMAKE_CURRENT_BINARY_DIR}/man/man1 ${page}
      DEPENDS ${page} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/make-man.py
      COMMENT "Man page ${stem}.1"
      VERBATIM)
    list(APPEND MORPHPACK_MAN_PAGES ${man})
  endforeach()
  add_custom_target(morphpack_man ALL DEPENDS ${MORPHPACK_MAN_PAGES})
  install(FILES ${MORPHPACK_MAN_PAGES} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()

# `cpack -G TGZ` (or `ninja package`): the same tree as an archive.
set(CPACK_PACKAGE_NAME morphpack)
set(CPACK_PACKAGE_VENDOR morphpack)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Error-bounded compression of blend shapes (morph targets)")
set(CPACK_GENERATOR TGZ)
set(CPACK_SOURCE_GENERATOR "")
set(CPACK_PACKAGE_FILE_NAME morphpack-${PROJECT_VERSION}-${CMAKE_SYSTEM_NAME}-${CMAKE_SYSTEM_PROCESSOR})
include(CPack)
