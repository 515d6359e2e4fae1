# Examples: plants and laws as FMUs (see examples/README.md).
