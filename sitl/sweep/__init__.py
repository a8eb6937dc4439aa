"""`rv-sitl sweep`: many seeded random fleets in process, across worker processes, to a CSV
and plots (faults.py: the `--faults` mix; runner.py: the runs; report.py: CSV and figures;
cli.py: the command line)."""
