"""Every test of the log sources runs on both CSV parsers: pyarrow's (when installed) and
the numpy fallback that a core install without pyarrow uses."""
from __future__ import annotations

import pytest

from roadclass.scenarios.sources import csv as csv_format


@pytest.fixture(autouse=True, params=["pyarrow", "numpy"])
def csv_parser(request, monkeypatch):
    """The CSV parser of the test: ``"pyarrow"`` (skipped without pyarrow) or ``"numpy"``."""
    if request.param == "pyarrow":
        pytest.importorskip("pyarrow")
        monkeypatch.setattr(csv_format, "FAST_READER", True)
        monkeypatch.setattr(csv_format, "FAST_READER_MIN_BYTES", 0)  # the test files are small
    else:
        monkeypatch.setattr(csv_format, "FAST_READER", False)
    return request.param
