"""The report of a stack: ``report.json`` and ``report.md``, old versions read
(:mod:`.tables`), the page ``report.html`` (:mod:`.html`, ``templates/``), plots and charts drawn
without matplotlib (:mod:`.plots`, :mod:`.charts`), JSON Schemas (``schemas/``)."""
