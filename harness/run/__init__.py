"""Running backends: the registry, the runner, the results store, nightly runs and benchmarks."""
