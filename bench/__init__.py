"""Benchmarks: ``python -m bench [NAME ...]`` runs them on one core and writes JSON to ``bench/out/``."""
