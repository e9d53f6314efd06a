"""``mplib build``: libraries for any car and road without hand-tuning (docs/build.md).

:mod:`~mplib.build.spec` (the spec and the trims and pairs it asks for) →
:mod:`~mplib.build.tasks` (trim sets, maneuvers with their duration search) →
:mod:`~mplib.build.cache`, :mod:`~mplib.build.executor` (where tasks run) →
:mod:`~mplib.build.family` (the build: libraries and ``index.json``). The Dask adapter
(:mod:`~mplib.build.dask_cluster`) sits at the edge; nothing else imports dask.
"""
