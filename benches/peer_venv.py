"""The virtual environment the peer scripts share (`benches/.venv`).

`ensure(pins)` re-runs the calling script inside it, first creating it and
installing any of the script's pinned packages that are missing or at
another version, so the scripts can run in any order. The scripts pin the
same numpy.
"""

import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

VENV = Path(__file__).resolve().parent / ".venv"
NUMPY = "numpy==2.2.6"


def missing(pins):
    """The pins not installed at their version in this interpreter."""
    out = []
    for pin in pins:
        name, version = pin.split("==")
        try:
            if metadata.version(name) != version:
                out.append(pin)
        except metadata.PackageNotFoundError:
            out.append(pin)
    return out


def ensure(pins):
    python = VENV / "bin" / "python"
    if Path(sys.prefix).resolve() == VENV.resolve():
        todo = missing(pins)
        if todo:
            subprocess.check_call([str(python), "-m", "pip", "install", "--quiet", *todo])
            os.execv(str(python), [str(python), *sys.argv])
        return
    if not python.exists():
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
    os.execv(str(python), [str(python), *sys.argv])
