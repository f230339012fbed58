"""The state file on disk: what is ours, what is damaged, what is left alone (no ROS)."""
from __future__ import annotations

import io
import json
import os
import zipfile

import numpy as np
import pytest

from gso_controller import state_file
from gso_controller.homeokinesis import Homeokinetic

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)


def saved(tmp_path, n=3, m=3):
    path = tmp_path / "state.npz"
    ctl = Homeokinetic(n, m)
    for _ in range(20):
        ctl.step(np.full(n, 0.1))
    ctl.save(path)
    return path, ctl


def npz(path, entries: dict) -> None:
    """An npz written entry by entry (np.savez's layout), with arbitrary content."""
    with zipfile.ZipFile(path, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)


def npy(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, array, allow_pickle=False)
    return buf.getvalue()


def test_a_saved_file_reads_back_with_its_sizes_and_state(tmp_path):
    path, ctl = saved(tmp_path, 3, 2)
    got = state_file.read(path)
    assert (got.n, got.m) == (3, 2)
    assert np.array_equal(got.state, ctl.snapshot()["state"])


@pytest.mark.parametrize("cut", [0, 10, 100, -10])
def test_empty_and_truncated_files_are_damaged_not_a_crash(tmp_path, cut):
    path, _ = saved(tmp_path)
    whole = path.read_bytes()
    path.write_bytes(whole[:cut] if cut >= 0 else whole[:cut])
    with pytest.raises(state_file.Damaged):
        state_file.read(path)


@pytest.mark.parametrize("meta", [
    {"n": 3, "m": 3, "params": {}, "counters": {}, "extra": 1},  # an extra key
    {"n": None, "m": 3, "params": {}},  # null size
    {"n": 10**12, "m": 10**12, "params": {}},  # huge: must not allocate n^2
    {"n": 3, "m": True, "params": {}},
    {"n": 3, "m": 3, "params": []},
    [1, 2, 3],
])
def test_crafted_metadata_is_rejected_before_anything_is_allocated(tmp_path, meta):
    path = tmp_path / "state.npz"
    npz(path, {"state.npy": npy(np.zeros(state_file.state_size(3, 3))),
               "meta.npy": npy(np.array(json.dumps(meta)))})
    with pytest.raises(state_file.Damaged):
        state_file.read(path)


def test_a_state_entry_claiming_a_huge_shape_is_rejected_from_its_header(tmp_path):
    path = tmp_path / "state.npz"
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                                  "shape": (10**12,)})
    npz(path, {"state.npy": b"\x93NUMPY\x01\x00" + header.getvalue()[8:],
               "meta.npy": npy(np.array(json.dumps({"n": 3, "m": 3, "params": {}})))})
    with pytest.raises(state_file.Damaged):
        state_file.read(path)


def test_params_of_another_program_in_a_file_of_ours_are_damage(tmp_path):
    path = tmp_path / "state.npz"
    npz(path, {"state.npy": npy(np.zeros(state_file.state_size(2, 2))),
               "meta.npy": npy(np.array(json.dumps({"n": 2, "m": 2,
                                                    "params": {"gama": 0.1}})))})
    with pytest.raises(ValueError, match="gama"):
        Homeokinetic.from_file(path)


def test_files_that_are_not_ours_are_recognised_and_not_read(tmp_path):
    yaml_file = tmp_path / "params.yaml"
    yaml_file.write_text("homeokinetic:\n  ros__parameters: {gamma: 0.1}\n")
    other_npz = tmp_path / "other.npz"
    np.savez(other_npz, weights=np.zeros(4))
    folder = tmp_path / "folder"
    folder.mkdir()
    (folder / "keep.txt").write_text("x")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)  # opening it for reading would block forever
    for p in (yaml_file, other_npz, folder, fifo):
        with pytest.raises(state_file.NotOurs):
            state_file.read(p)
    assert yaml_file.read_text().startswith("homeokinetic")


def test_quarantine_keeps_every_damaged_copy_numbered(tmp_path):
    path = tmp_path / "state.npz"
    for i in (1, 2, 3):
        path.write_bytes(b"PK\x03\x04 damaged %d" % i)
        assert state_file.quarantine(path) == tmp_path / f"state.npz.corrupt.{i}"
    assert (tmp_path / "state.npz.corrupt.2").read_bytes() == b"PK\x03\x04 damaged 2"
    assert not path.exists()


def test_temp_files_of_an_interrupted_save_are_cleaned_and_nothing_else(tmp_path):
    import os
    import time
    path, _ = saved(tmp_path)
    for name, data in (("state.npz.abc12345.tmp", b"half"), ("other.npz.abc.tmp", b"not ours")):
        (tmp_path / name).write_bytes(data)
        os.utime(tmp_path / name, (time.time() - 60, time.time() - 60))
    removed = state_file.clean_temps(path)
    assert [p.name for p in removed] == ["state.npz.abc12345.tmp"]
    assert (tmp_path / "other.npz.abc.tmp").exists() and path.exists()


def test_saving_through_a_symlink_updates_its_target_and_keeps_the_link(tmp_path):
    real = tmp_path / "real" / "state.npz"
    real.parent.mkdir()
    link = tmp_path / "state.npz"
    link.symlink_to(real)
    ctl = Homeokinetic(2, 2)
    ctl.step(np.array([0.1, 0.2]))
    assert ctl.save(link) == real
    assert link.is_symlink() and state_file.read(real).state[0] == 1.0


def test_a_save_that_cannot_be_written_raises_oserror_and_leaves_no_temp(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(OSError):
        Homeokinetic(2, 2).save(blocker / "state.npz")  # parent path is a file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_a_state_path_below_a_file_reads_as_missing_not_a_crash(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert state_file.classify(blocker / "state.npz") == "missing"
    with pytest.raises(FileNotFoundError):
        state_file.read(blocker / "state.npz")


@pytest.mark.parametrize("name", ["*", "ctl?.npz", "[ab].npz"])
def test_clean_up_of_interrupted_saves_matches_the_file_name_literally(tmp_path, name):
    """A state_file with glob characters in its name removes only its own leftovers: not
    other programs' .tmp files, not another controller's, not a save in progress."""
    import os
    import time

    from gso_msgs_py.files import clean_temps
    old = time.time() - 60
    mine = tmp_path / f"{name}.abcd1234.tmp"
    others = [tmp_path / "notes.txt.tmp", tmp_path / "x.y.tmp", tmp_path / "ctl1.npz.abcd1234.tmp",
              tmp_path / "a.npz.abcd1234.tmp", tmp_path / f"{name}.short.tmp"]
    for p in [mine, *others]:
        p.write_bytes(b"data")
        os.utime(p, (old, old))
    fresh = tmp_path / f"{name}.efgh5678.tmp"  # a save in progress (written just now)
    fresh.write_bytes(b"being written")
    removed = clean_temps(tmp_path / name)
    assert removed == [mine] and not mine.exists()
    assert all(p.exists() for p in others) and fresh.exists()
