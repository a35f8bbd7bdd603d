"""Running episodes and experiment plans: one episode (:mod:`.run`), seeded parallel jobs
(:mod:`.jobs`), the journal that lets an interrupted experiment resume (:mod:`.journal`), the
plan runner (:mod:`.runner`) and the files a run writes (:mod:`.outputs`)."""
