"""What a run looks like: figures (``figures``, the chronophotograph ``chrono``, matplotlib on demand ``mpl``),
``report.html`` (``html``), video and viewer (``render``), exports (``export``), a sweep's figure
(``sweep_figure``).

All take a ``pipeline.files.motion.Motion`` (the video and viewer a ``validate.plan.Plan``, which adds the
MuJoCo model).
"""
