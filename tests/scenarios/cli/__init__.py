"""Tests of the command line (a package, so test_calibrate.py may share its name with tests/estimators/test_calibrate.py)."""
