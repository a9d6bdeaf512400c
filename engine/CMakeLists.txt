# The pure engine: standard library only (no gRPC, SQLite or logging).
add_library(motiondb_engine STATIC
  auto_cut.cc
  blend.cc
  bvh_lexer.cc
  bvh_reader.cc
  bvh_writer.cc
  candidate_embedding.cc
  direction_features.cc
  file_io.cc
  frame_track.cc
  clip.cc
  energy.cc
  grouping.cc
  joint_mapping.cc
  kinematics.cc
  kinematics_simd.cc
  kmeans.cc
  large_buffer.cc
  mapped_file.cc
  motion_rows.cc
  mirror.cc
  motion_features.cc
  numeric_limits.cc
  parallel.cc
  pose_blocks.cc
  ranking.cc
  retrieval_eval.cc
  rhythm_features.cc
  rotation.cc
  rotation_simd.cc
  signature.cc
  similarity.cc
  smoothed_motion.cc
  smoothing_simd.cc
  value_check_simd.cc)
target_include_directories(motiondb_engine PUBLIC ${PROJECT_SOURCE_DIR})
# Highway (Debian libhwy-dev): the SIMD lanes of the rotation math (rotation_simd.cc), of the
# moving average (smoothing_simd.cc), of forward kinematics (kinematics_simd.cc) and of the
# range check (value_check_simd.cc), compiled per instruction set and dispatched at run time.
find_package(hwy 1.0 CONFIG REQUIRED)
target_link_libraries(motiondb_engine PRIVATE hwy::hwy Threads::Threads)
target_compile_definitions(motiondb_engine PUBLIC MOTIONDB_VERSION="${PROJECT_VERSION}")
# Forward kinematics in lanes must round as the scalar code does: no fused multiply-adds.
set_source_files_properties(kinematics_simd.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
