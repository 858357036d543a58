# Benchmarks (MORPHPACK_BUILD_BENCH=ON).
find_package(benchmark REQUIRED)

# codec_bench measures packed sizes, and the runtime's decode and blend speed on the ICT-FaceKit
# expressions side by side with meshopt_decodeVertexBuffer (see docs/runtime.md).
add_executable(codec_bench codec_bench.cpp)
target_link_libraries(codec_bench PRIVATE morphpack_formats meshoptimizer::meshoptimizer benchmark::benchmark)

# Deterministic synthetic rigs (OBJ) for the whole-pipeline benchmark, scripts/bench-pipeline.py.
add_executable(make_synthetic_rig make_synthetic_rig.cpp)

# Kernel timings (OBJ parse MB/s, diff, threshold, quantize) on the ICT-FaceKit expressions
# unpacked by scripts/bench-pipeline.py (see docs/benchmarks.md).
add_executable(kernels_bench kernels_bench.cpp)
target_link_libraries(kernels_bench PRIVATE morphpack_formats benchmark::benchmark)

# In-process parts of the rate-distortion benchmark, scripts/bench-rd.py (docs/rate-distortion.md):
# meshopt's vertex codec on quantized deltas, and the error of a peer's GLB after decoding.
add_executable(rd_bench rd_bench.cpp)
target_link_libraries(rd_bench PRIVATE morphpack_formats meshoptimizer::meshoptimizer)

# The runtime's decode and blend speed on given packed files, side by side (docs/runtime.md).
add_executable(file_decode_bench file_decode_bench.cpp)
target_link_libraries(file_decode_bench PRIVATE morphpack_formats benchmark::benchmark)
