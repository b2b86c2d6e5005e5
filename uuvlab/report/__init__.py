"""Reports people can share: one self-contained HTML file per run (and its PDF print).

Above ``uuvlab.plots`` (it lays out their figures) and below the workspace and the
command line: ``uuvlab report`` and the dashboard's download buttons both call
:func:`uuvlab.report.build.build_report`.
"""
