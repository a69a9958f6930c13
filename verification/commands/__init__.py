"""Subcommands of the beamcheck CLI; each has ``add_args(parser)`` and ``run(args)``."""
