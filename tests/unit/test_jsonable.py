"""The one JSON conversion (issue 19, section 2): complex numbers as [re, im] pairs
everywhere, non-finite floats as null, and the build cache's tagged arrays still round-trip."""

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mplib.families.tasks import record_to_json, trim_from_json
from mplib.jsonable import jsonable
from mplib.library import TrimRecord


def test_complex_numbers_are_re_im_pairs_whatever_holds_them():
    eig = np.array([-1.0 + 2.0j, -1.0 - 2.0j, 0.5 + 0.0j])
    pairs = [[-1.0, 2.0], [-1.0, -2.0], [0.5, 0.0]]
    assert jsonable(eig) == pairs
    assert jsonable(list(eig)) == pairs
    assert jsonable({"e": eig[0]}) == {"e": [-1.0, 2.0]}
    assert jsonable(np.complex128(1 - 1j)) == [1.0, -1.0]


def test_non_finite_floats_become_null_unless_kept():
    data = {"a": np.array([1.0, np.nan, np.inf]), "b": float("-inf"), 3: np.float32(0.5)}
    assert json.loads(json.dumps(jsonable(data), allow_nan=False)) == {
        "a": [1.0, None, None], "b": None, "3": 0.5}
    kept = jsonable(data, finite=False)
    assert math.isnan(kept["a"][1]) and kept["a"][2] == math.inf and kept["b"] == -math.inf


def test_dataclasses_and_paths_become_plain_data():
    @dataclass
    class Result:
        path: Path
        values: np.ndarray
        count: np.int64

    assert jsonable(Result(Path("out/lib.h5"), np.arange(3), np.int64(7))) == {
        "path": "out/lib.h5", "values": [0, 1, 2], "count": 7}


def test_the_cache_encoding_round_trips_a_trim_exactly():
    record = TrimRecord(name="q1", body_state=np.array([2.0, -0.3, 1.1]),
                        input=np.array([0.2, 0.05]),
                        eigenvalues=np.array([-1.0 + 2.0j, -1.0 - 2.0j, -3.0]),
                        stable=True, residual=float("nan"), paper_id="q1",
                        extra={"slip": np.array([0.1, np.inf])})
    text = json.dumps(record_to_json(record))
    assert '"complex": [[-1.0, 2.0], [-1.0, -2.0], [-3.0, 0.0]]' in text  # the file format
    back = trim_from_json(json.loads(text))
    np.testing.assert_array_equal(back.eigenvalues, record.eigenvalues)
    np.testing.assert_array_equal(back.extra["slip"], record.extra["slip"])
    assert math.isnan(back.residual) and back.body_state.tolist() == [2.0, -0.3, 1.1]
