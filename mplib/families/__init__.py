"""``mplib build``: libraries for any car and road without hand-tuning (docs/build.md).

:mod:`~mplib.families.spec` (the spec and the trims and pairs it asks for) →
:mod:`~mplib.families.tasks` (trim sets, maneuvers with their duration search) →
:mod:`~mplib.families.cache`, :mod:`~mplib.families.executor` (where tasks run) →
:mod:`~mplib.families.family` (the build: libraries and ``index.json``). The Dask adapter
(:mod:`~mplib.families.dask_cluster`) sits at the edge; nothing else imports dask.
:mod:`~mplib.families.config_kinds` holds every config kind and its JSON Schema.
"""
