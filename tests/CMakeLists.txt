find_package(GTest REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

file(GLOB MORPHPACK_UNIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(morphpack_unit_tests ${MORPHPACK_UNIT_SOURCES})
target_link_libraries(morphpack_unit_tests PRIVATE morphpack_formats GTest::gtest_main)
target_compile_definitions(morphpack_unit_tests PRIVATE
  MORPHPACK_TESTDATA="${PROJECT_SOURCE_DIR}/testdata"
  MORPHPACK_CORPUS="${PROJECT_SOURCE_DIR}/../shared/corpus")
include(GoogleTest)
gtest_discover_tests(morphpack_unit_tests DISCOVERY_TIMEOUT 60)

# Golden tests (lit + FileCheck from llvm-14-tools), one feature per .test file.
find_program(LIT_PY lit.py PATHS /usr/lib/llvm-14/build/utils/lit NO_DEFAULT_PATH REQUIRED)
find_program(FILECHECK FileCheck PATHS /usr/lib/llvm-14/bin NO_DEFAULT_PATH REQUIRED)
configure_file(lit.site.cfg.py.in ${CMAKE_CURRENT_BINARY_DIR}/lit.site.cfg.py @ONLY)
add_test(NAME lit
  COMMAND ${Python3_EXECUTABLE} ${LIT_PY} -sv --param site=${CMAKE_CURRENT_BINARY_DIR}/lit.site.cfg.py
          ${CMAKE_CURRENT_SOURCE_DIR}/lit)
set_tests_properties(lit PROPERTIES TIMEOUT 1800)

# Build-system integration, install and packaging tests (tests/integration, tests/install).
add_subdirectory(integration)
