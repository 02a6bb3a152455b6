"""The benchmark harness (``make bench``, ``deltagen bench``).

Loaded as a package from its folder by ``deltagen.cli.bench.load_bench`` (no
sys.path change); ``run.main`` runs everything and writes bench/results.md.
"""
