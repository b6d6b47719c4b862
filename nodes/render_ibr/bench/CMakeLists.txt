# Frame time per method on a synthetic street. ctest only checks that it runs
# (label "bench"); figures come from running build/bin/bench_render_ibr.
