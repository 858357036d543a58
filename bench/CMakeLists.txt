# Benchmarks (MORPHPACK_BUILD_BENCH=ON). codec_bench measures packed sizes and decode speed on
# the ICT-FaceKit expressions against meshopt_decodeVertexBuffer (see docs/format-packed.md).
add_executable(codec_bench codec_bench.cpp)
target_link_libraries(codec_bench PRIVATE morphpack_formats meshoptimizer::meshoptimizer)

# Deterministic synthetic rigs (OBJ) for the whole-pipeline benchmark, scripts/bench-pipeline.py.
add_executable(make_synthetic_rig make_synthetic_rig.cpp)

# Kernel timings (OBJ parse MB/s, diff, threshold, quantize) on the ICT-FaceKit expressions
# unpacked by scripts/bench-pipeline.py (see docs/benchmarks.md).
find_package(benchmark REQUIRED)
add_executable(kernels_bench kernels_bench.cpp)
target_link_libraries(kernels_bench PRIVATE morphpack_formats benchmark::benchmark)
