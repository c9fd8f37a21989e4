"""Shared fixtures of the Python tests: small synthetic volumes (at most 48^3)."""

import os
import subprocess
import sys

import numpy as np
import pytest


def ball(n=24, radius=0.3, inside=1.0, outside=0.0, dtype=np.float32, shape=None):
    """A ball of value `inside` in a cube of `outside`, indexed [z, y, x]."""
    nz, ny, nx = shape or (n, n, n)
    z, y, x = np.meshgrid(
        (np.arange(nz) + 0.5) / nz - 0.5,
        (np.arange(ny) + 0.5) / ny - 0.5,
        (np.arange(nx) + 0.5) / nx - 0.5,
        indexing="ij",
    )
    r = np.sqrt(x * x + y * y + z * z)
    v = np.where(r < radius, inside, outside)
    return v.astype(dtype)


# Opacity 0 below 40, ramping to 0.6 per unit distance at 60 and above.
OPACITY = [(0.0, 0.0), (40.0, 0.0), (60.0, 0.6), (100.0, 0.6)]
COLOR = [(0.0, 1.0, 1.0, 1.0), (100.0, 1.0, 0.9, 0.8)]


@pytest.fixture
def ball100():
    """24^3 float32 ball: 100 inside (opaque), 0 outside (transparent)."""
    return ball(24, inside=100.0, outside=0.0)


@pytest.fixture(scope="session")
def core():
    from shadowless import core as c

    return c


def resident_mib():
    """VmRSS of this process in MiB (/proc/self/status); skips the test where there is none."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    pytest.skip("no VmRSS in /proc/self/status")


def run_cli(*args, timeout=180, env=None):
    """Run `python -m shadowless.cli ARGS` with this interpreter; a CompletedProcess whose
    stdout and stderr are str with '\r' kept (no universal-newline translation)."""
    r = subprocess.run(
        [sys.executable, "-m", "shadowless.cli", *[str(a) for a in args]],
        capture_output=True,
        timeout=timeout,
        env=env if env is not None else os.environ.copy(),
    )
    r.stdout = r.stdout.decode("utf-8", "replace")
    r.stderr = r.stderr.decode("utf-8", "replace")
    return r


def assert_bad_input(r, *needles):
    """A CLI run that refused bad input: exit status 2 and one stderr line
    `shadowless: error: ...` naming every needle, no traceback."""
    assert r.returncode == 2, f"rc={r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert "Traceback" not in r.stderr
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("shadowless: error: "), lines[0]
    for n in needles:
        assert str(n) in lines[0], (n, lines[0])
