"""Files a run writes and reads: written whole or not at all (:mod:`.atomic`), locked output
folders and what a run owns (:mod:`.outputs`), numbers read from text lines (:mod:`.textio`),
sequence names as they are matched (:mod:`.names`)."""
