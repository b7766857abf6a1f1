"""Outputs are all-or-nothing."""

import pytest

from flagella.io.atomic import atomic_path, write_json
from flagella.io.outputs import staged_output_dir


def test_failed_write_leaves_the_old_file(tmp_path):
    p = tmp_path / "a.json"
    write_json(p, {"v": 1})
    with pytest.raises(RuntimeError), atomic_path(p) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert p.read_text().strip().endswith("}")
    assert [q.name for q in tmp_path.iterdir()] == ["a.json"]


def test_staged_dir_moves_everything_or_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError), staged_output_dir(out) as st:
        (st / "x.txt").write_text("x")
        raise RuntimeError
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
    with staged_output_dir(out) as st:
        (st / "sub").mkdir()
        (st / "sub" / "y.txt").write_text("y")
    assert (out / "sub" / "y.txt").read_text() == "y"


def test_nan_becomes_null(tmp_path):
    import json
    import math

    write_json(tmp_path / "n.json", {"a": math.nan, "b": [1.0, math.inf]})
    assert json.loads((tmp_path / "n.json").read_text()) == {"a": None, "b": [1.0, None]}
