"""The experiments proper: Table I and YAML sweeps (:mod:`.experiment`), the margin trade-off
(:mod:`.margins`), mixed traffic (:mod:`.mixed`), whether perception confidence tracks its
error (:mod:`.perception_stats`), and their defaults in a module that imports nothing heavy
(:mod:`.defaults`).

Importing this package imports nothing else, so the CLI's help can read the defaults.
"""
