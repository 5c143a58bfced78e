"""(g) The same input gives byte-identical files whatever the thread count (report.json equal
once its timings are removed)."""

import pytest

from conftest import run_ok, snapshot


@pytest.mark.parametrize("args", [
    pytest.param(["idealized"], id="default"),
    pytest.param(["idealized", "--wall-thickness-ilt", "3", "--regions", "wall"], id="ilt-wall"),
])
def test_thread_count_does_not_change_output(tmp_path, args):
    one = snapshot(run_ok(args + ["--threads", "1"], tmp_path / "t1"))
    two = snapshot(run_ok(args + ["--threads", "2"], tmp_path / "t2"))
    again = snapshot(run_ok(args + ["--threads", "2"], tmp_path / "t2b"))
    assert one.keys() == two.keys() == again.keys()
    differ = sorted(k for k in one if one[k] != two[k] or two[k] != again[k])
    assert not differ, f"files that depend on the thread count or the run: {differ}"
