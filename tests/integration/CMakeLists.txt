# Build-system integration tests: the example Makefile's incremental builds (testdata/face and,
# with the corpus, ICT-FaceKit), the CMake + Ninja example, man pages, and install + consumer.
# A script that exits 77 is reported as skipped (the corpus is absent).
set(MORPHPACK_CORPUS_DIR ${PROJECT_SOURCE_DIR}/../shared/corpus)

add_test(NAME integration.make-face
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make-incremental.sh
          --bin ${CMAKE_BINARY_DIR}/bin --src ${PROJECT_SOURCE_DIR}/testdata/face)
add_test(NAME integration.make-ict-facekit
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make-incremental.sh --bin ${CMAKE_BINARY_DIR}/bin
          --ict ${MORPHPACK_CORPUS_DIR}/ict-facekit/FaceXModel_neutral_expressions.tar.xz)
add_test(NAME integration.cmake-ninja
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cmake-ninja.sh --bin ${CMAKE_BINARY_DIR}/bin)
add_test(NAME integration.man-pages
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/man-pages.sh --build ${CMAKE_BINARY_DIR})
if(MORPHPACK_SANITIZE)
  # The consumer builds against plain pkg-config flags, which cannot carry the sanitizer
  # runtimes; the plain build runs this test.
  add_test(NAME integration.install
    COMMAND sh -c "echo 'SKIPPED integration.install: sanitizer build (the plain build runs it)'; exit 77")
else()
  add_test(NAME integration.install
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/run.sh ${CMAKE_BINARY_DIR})
endif()
set_tests_properties(integration.make-face integration.make-ict-facekit integration.cmake-ninja
                     integration.man-pages integration.install
  PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200)
# Each runs make or ninja -j2 itself: keep them from running side by side with each other.
set_tests_properties(integration.make-face integration.make-ict-facekit integration.cmake-ninja
                     integration.install PROPERTIES RESOURCE_LOCK morphpack_integration_cpu)
add_test(NAME integration.docs-in-sync
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs-in-sync.py)
