"""The scoring: results read from sweeps and reports, the statistics, the
verdicts, the board and the figures. Imports no torch."""
