"""The absl launcher, resumable sweeps and reports for hetero-suite.

    python -m launch.run --config=configs/insert4.py
    python -m launch.report workdir/insert4 baselines/scores/insert4.json
"""
