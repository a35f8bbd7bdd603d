"""What an episode and an experiment measure: the ground-truth checks (:mod:`.ground_truth`,
:mod:`.formation_check`), the lower bounds times are judged against (:mod:`.formation_bound`,
:mod:`.lane_change_bound`), an episode's metrics (:mod:`.metrics`) and the summaries of an
experiment's rows (:mod:`.tables`)."""
