"""Command modules of the ``gearspall`` CLI registered by ``synth`` (see synth.cli)."""
