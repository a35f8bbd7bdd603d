"""Running episodes, computing their metrics and writing their outputs, one sub-package per
job: :mod:`.measures` (ground-truth checks, metrics, tables), :mod:`.running` (episodes,
jobs, the plan runner, output files), and above them :mod:`.studies` (the experiments),
:mod:`.benchmarks` (``muacp bench``, ``muacp peer``) and :mod:`.reporting` (the HTML
report, the terminal summary)."""
