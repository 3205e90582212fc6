"""Benchmark scripts: speed measured as ratios against same-run references."""
