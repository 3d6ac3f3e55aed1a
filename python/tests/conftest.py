"""Shared fixtures: the repository, the `caustica` command-line binary, a small scene."""

import os
import pathlib
import shutil

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> str:
    """The `caustica` binary: $CAUSTICA_BIN, else the repository's release or debug build."""
    env = os.environ.get("CAUSTICA_BIN")
    if env:
        return env
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "caustica"
        if p.is_file():
            return str(p)
    found = shutil.which("caustica")
    if found:
        return found
    pytest.fail("no caustica binary: run `cargo build --release` or set CAUSTICA_BIN")


def read_pfm(path) -> np.ndarray:
    """A colour PFM as float32 (H, W, 3), top row first."""
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(h, w, 3)[::-1].astype(np.float32)
