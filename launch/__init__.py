"""The absl launcher and reports for hetero-suite experiments.

Not implemented yet: issue #5.
"""
