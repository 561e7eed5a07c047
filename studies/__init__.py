"""Applications on top of the libraries: the benchmark, the paper's reproduction, the
decoupled-model validation and a demo, with what they share (the policy table, report writing,
plotting).

Run them as ``python -m studies.benchmark``, ``python -m studies.reproduce``,
``python -m studies.validate`` and ``python -m studies.demo``. Nothing in ``sphere_env``,
``baselines`` or ``agents`` imports this package.
"""
