"""One library function per subcommand (:mod:`.track`, :mod:`.demo`, :mod:`.bench`,
:mod:`.score`, :mod:`.conventions`), and the command line that calls them (:mod:`.cli` the
parser, :mod:`.handlers` what each subcommand does); :mod:`.annotate` draws results on frames."""
