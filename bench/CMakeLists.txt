# Benchmarks are programs run on demand (bench/README.md), never tests.
