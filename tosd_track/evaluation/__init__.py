"""Experiments and stacks as data (:mod:`.experiments`), run by one tracker loop
(:mod:`.runner`) and scored: the one-pass and supervised experiments (:mod:`.protocols`), the
VOT2020+ runs (:mod:`.multistart_run`, :mod:`.realtime`) and their scoring
(:mod:`.stack_scoring`), result folders (:mod:`.scoring`) into the report's figures
(:mod:`.entries`)."""
