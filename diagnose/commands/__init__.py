"""Command modules of the ``gearspall`` CLI that ``diagnose`` registers."""
