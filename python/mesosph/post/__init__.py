"""Post-processing of trapdoor run folders: the analyses of the seed's sections 4 and 5.

Pure numpy + matplotlib; never imports the Rust extension. Entry points:

* :func:`mesosph.post.rundir.load_run` - read a run folder (the contract in docs/postprocessing.md)
* :func:`mesosph.post.report.make_report` - figures, ``report.html`` and ``summary.json`` update
* :func:`mesosph.post.compare.compare` - overlay the GRCs of several runs and tabulate summaries
"""

from .options import PostOptions
from .rundir import Geometry, Run, RunFolderError, Snapshot, load_run, load_snapshot

__all__ = [
    "Geometry",
    "PostOptions",
    "Run",
    "RunFolderError",
    "Snapshot",
    "load_run",
    "load_snapshot",
]
