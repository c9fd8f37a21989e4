# FuzzCore: the seeded random driver over the core API (docs/reliability.md, "Fuzzing").
# ctest runs a short fixed-seed run; scripts/sanitize.sh runs 10,000 cases under ASan + UBSan.
add_executable(FuzzCore FuzzCore.cxx FuzzCase.cxx)
target_link_libraries(FuzzCore PRIVATE shadowless_core)
target_compile_options(FuzzCore PRIVATE -Wall -Wextra)
add_test(NAME fuzz.FuzzCore COMMAND FuzzCore --seed 1 --cases 500)
set_tests_properties(fuzz.FuzzCore PROPERTIES LABELS "fuzz" TIMEOUT 300)
