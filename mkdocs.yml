# The documentation site: `pip install -e ".[docs]" && mkdocs serve` (or `mkdocs build
# --strict`, as tests/test_docs.py and CI run it: every warning is an error).
site_name: muacp
site_description: Multi-uncertainty aware autonomous cooperative planning for vehicle platoons
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - User guide:
      - Quick start: guide/quickstart.md
      - Scenario format: guide/scenario-format.md
      - Methods: guide/methods.md
      - Commands: guide/commands.md
      - Experiments: guide/experiments.md
      - Simulators: guide/simulators.md
      - Curved roads and CommonRoad benchmarks: guide/real-roads.md
      - Ray cluster: guide/cluster.md
      - Python API: guide/python-api.md
      - Outputs: guide/outputs.md
      - Hostile inputs: guide/hostile-inputs.md
  - Results:
      - Summary: results/index.md
      - Table I: results/table1.md
      - Interaction suite: results/interaction.md
      - Margin trade-off: results/margins.md
      - Mixed traffic: results/mixed-traffic.md
      - Faults: results/faults.md
      - Occlusion: results/occlusion.md
      - Confidence against box error: results/perception-stats.md
      - Rain regularizer: results/regularizer.md
      - Benchmark: results/benchmark.md
      - Where a planning call spends its time: results/performance-stages.md
      - "The planner core: compiled iteration, fatrop, HPIPM": results/performance-core.md
      - Other simulators: results/simulators.md
      - Real roads (CommonRoad): results/real-roads.md
      - Beside CommonRoad's reactive planner: results/real-roads-peer.md
  - Reference:
      - API: reference/api.md
      - Scenario blocks: reference/config.md
  - Architecture: architecture.md

# The measured outputs under data/ are linked from the results pages, not pages of their own.
not_in_nav: |
  /data/**
exclude_docs: |
  /hooks/

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

hooks:
  - docs/hooks/brackets.py

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/hooks/brackets.py:LiteralBrackets
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: false
