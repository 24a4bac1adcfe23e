"""The live dashboard: a local web page showing a run (camera with perception, tree, blackboard, command, map) with
a STOP button. :class:`~roverbt.dashboard.server.Dashboard` serves it; :class:`~roverbt.dashboard.observer.
DashboardObserver` feeds it from a runner's ``on_tick``.

Import the submodules (``roverbt.dashboard.server``, ``roverbt.dashboard.observer``): this package itself imports
nothing, so naming it costs nothing where no dashboard is asked for.
"""
