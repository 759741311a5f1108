"""The tests of the log sources that read CSV run on both CSV parsers: pyarrow's (when
installed) and the numpy fallback that a core install without pyarrow uses.  Modules
that read no CSV (MF4, CAN, options) run once, with the installed default."""
from __future__ import annotations

import pytest

from roadclass.scenarios.sources import csv as csv_format

#: Test modules that read no CSV file.
CSV_FREE = {"test_mf4", "test_can", "test_options"}


def pytest_generate_tests(metafunc):
    if "csv_parser" in metafunc.fixturenames and metafunc.module.__name__.rsplit(".", 1)[-1] not in CSV_FREE:
        metafunc.parametrize("csv_parser", ["pyarrow", "numpy"], indirect=True)


@pytest.fixture(autouse=True)
def csv_parser(request, monkeypatch):
    """The CSV parser of the test: ``"pyarrow"`` (skipped without pyarrow), ``"numpy"``,
    or ``"default"`` (whatever is installed) in a module of ``CSV_FREE``."""
    param = getattr(request, "param", "default")
    if param == "pyarrow":
        pytest.importorskip("pyarrow")
        monkeypatch.setattr(csv_format, "FAST_READER", True)
        monkeypatch.setattr(csv_format, "FAST_READER_MIN_BYTES", 0)  # the test files are small
    elif param == "numpy":
        monkeypatch.setattr(csv_format, "FAST_READER", False)
    return param
