"""The native module's stub (handwheel/_handwheel.pyi) matches the built module (mypy's
stubtest), and the package ships it with py.typed."""

import subprocess
import sys
from pathlib import Path

import handwheel


def test_the_stub_matches_the_native_module():
    p = subprocess.run([sys.executable, "-m", "mypy.stubtest", "handwheel._handwheel"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr


def test_the_package_is_typed_and_documented():
    root = Path(handwheel.__file__).parent
    assert (root / "py.typed").is_file() and (root / "_handwheel.pyi").is_file()
    for name in handwheel.__all__:
        assert getattr(handwheel, name).__doc__, name


def test_the_package_type_checks_strictly_against_its_stub():
    p = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental", "-p", "handwheel"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
