"""How runs are carried out: worker processes (:mod:`.pool`), tasks and their
executors, local or Ray (:mod:`.executors`), progress bars (:mod:`.progress`) and thread
settings (:mod:`.threads`)."""
