"""The tracker's components, one job each; :class:`tosd_track.Tracker` runs them in order.

* :mod:`.geometry`: the working frame (a crop resampled so the target is ``template_px``
  across) and the way back to frame pixels; input checks on frames and boxes;
* :mod:`.appearance`: the colour model (foreground / background histograms) and the template
  model (correlation channels, first and running templates);
* :mod:`.proposals`: the dense proposal map, the motion prior and its peaks;
* :mod:`.describer`: TOSD descriptors of the candidates' object masks (hand-crafted or learned);
* :mod:`.cues`: the candidates' match against the target, shape and colour weighted by their
  reliability;
* :mod:`.search`: one crop through the whole pipeline (proposals, objects, descriptors, scores);
* :mod:`.redetect`: a lost target searched for over the whole frame, a few tiles a frame;
* :mod:`.scale`: the scale search around the located centre;
* :mod:`.state`: lost / found, with hysteresis, relative to the target's score level.
"""
