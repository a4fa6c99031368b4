"""Regions and their overlaps: box and polygon conventions (:mod:`.shapes`), region lists
of any kind (:mod:`.lists`), VOT masks (:mod:`.masks`), geometric and the toolkits' pixel-exact
overlaps (:mod:`.overlap`, :mod:`.raster`, :mod:`.mask_raster`)."""
