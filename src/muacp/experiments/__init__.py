"""Running episodes, computing their metrics and writing their outputs."""
