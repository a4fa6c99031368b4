"""Running tosd-track inside the field's toolkits: got10k (:mod:`.got10k`) and the official VOT
toolkit through the TraX protocol (:mod:`.trax`, :mod:`.vot_workspace`)."""
