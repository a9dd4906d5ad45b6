"""Command modules of the ``gearspall`` CLI registered by ``diagnose`` (see synth.cli)."""
