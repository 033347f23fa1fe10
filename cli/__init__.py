"""The command line (``run_sim.py``): options, the ``--config`` file, progress, summaries, outputs, viewer, video."""
