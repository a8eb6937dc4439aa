"""The pure rendezvous core: topology, shortest-path tree, hierarchy (Algorithm 1), control
law (eqs. 1, 8-10), faults and link-state flooding (Algorithm 2).

Nothing here does I/O or reads a clock: every function takes plain values and the time as an
argument, and returns plain values. The layering is checked by import-linter contracts in
pyproject.toml and by tests/core/test_purity.py.
"""
