"""Showing what ran: the HTML page of a run or experiment folder (:mod:`.report`) and the
compact summary an experiment prints to the terminal (:mod:`.terminal`)."""
