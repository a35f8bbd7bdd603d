"""muacp's tests: a regular package, so that ``tests.helpers`` is this one even where a
dependency installs a top-level ``tests`` package of its own (commonroad-crime 0.4.5 does)."""
