"""Command modules of the ``gearspall`` CLI that ``synth`` registers."""
