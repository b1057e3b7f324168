# libFuzzer targets for the loaders of user files (the "fuzz" preset: clang,
# every target built with -fsanitize=fuzzer-no-link plus ASan and UBSan).
# scripts/test.sh builds and runs them for a bounded time, seeded with the
# real files of examples/.
foreach(name field_fuzz vehicle_fuzz)
  add_executable(${name} ${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(field_fuzz PRIVATE rowpilot::maps)
target_link_libraries(vehicle_fuzz PRIVATE rowpilot::vehicle_model)
# The pose decoders (the inputs library).
add_executable(pose_fuzz pose_fuzz.cpp)
target_link_options(pose_fuzz PRIVATE -fsanitize=fuzzer)
target_link_libraries(pose_fuzz PRIVATE rowpilot::inputs)
