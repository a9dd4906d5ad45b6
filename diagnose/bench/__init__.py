"""``gearspall bench``: every detector on the same held-out runs, leak-checked.

The benchmark of ``docs/benchmark.md``: the physics-derived detector, single
condition indicators with a threshold, the classical pipelines and the CNN,
fitted on training runs only and scored on whole speed cells, speed x load
cells, spall sizes and machines never seen in training, through an SNR sweep
of re-noised test runs and on a perturbed-simulator test set; then the real
recordings. Results go to ``RESULTS/results.md``, ``results.json`` (with the
command, seeds, dataset manifest hash and package versions) and plots.

=================  ===========================================================
module             owns
=================  ===========================================================
``noise``          re-noising test runs to a stated SNR, deterministically
``evidence``       features and physics scores of every run, cached
``detectors``      thresholds at a false-alarm rate on healthy training runs
``scoring``        detection and sizing figures of one method on some runs
``protocol``       axes x seeds x methods x noise conditions
``perturbed``      the perturbed-simulator test set
``monitored``      machines monitored against their own healthy history
``real``           the real recordings (leave-one-load-out, sim-to-real)
``leakage``        the leakage check
``goals``          the issue's goals, measured
``results``        tables, Markdown, JSON and plots
``run``            :func:`run_bench`, the command's whole job
=================  ===========================================================
"""

from __future__ import annotations

from diagnose.bench.run import run_bench

__all__ = ["run_bench"]
