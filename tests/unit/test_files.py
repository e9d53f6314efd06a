"""The one atomic write (issue 19, section 2): the build cache, the family's index entries
and the working copy of a shipped library all appear whole or not at all."""

import os
import stat

import pytest

from mplib.families.cache import Cache
from mplib.files import write_atomically
from mplib.resources import WorkingLibrary


def test_a_failed_fill_leaves_the_old_file_and_no_temp(tmp_path):
    target = tmp_path / "index.json"
    target.write_text("old")

    def fill(temp):
        temp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(target, fill)
    assert target.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["index.json"]


def test_a_cache_entry_is_whole_and_gets_the_users_file_mode(tmp_path):
    old = os.umask(0o022)
    try:
        cache = Cache(tmp_path / "cache")
        cache.put("k1", "trims", {"x": [1.0, 2.0]})
    finally:
        os.umask(old)
    assert cache.get("k1") == {"x": [1.0, 2.0]}
    assert os.listdir(cache.folder) == ["k1.json"]
    assert stat.S_IMODE(cache.path("k1").stat().st_mode) == 0o644  # not mkstemp's 0600


def test_the_working_copy_is_made_once_and_whole(tmp_path):
    shipped, local = tmp_path / "shipped.h5", tmp_path / "work" / "lib.h5"
    shipped.write_bytes(b"library bytes")
    local.parent.mkdir()
    files = WorkingLibrary(shipped, local, "a note")
    assert files.for_writing() == local and local.read_bytes() == b"library bytes"
    local.write_bytes(b"written since")
    assert files.for_writing() == local and local.read_bytes() == b"written since"
    assert os.listdir(local.parent) == ["lib.h5"]
