"""--backend ray --address to a cluster that is not there: an error naming the address after a timeout, no hang."""

from __future__ import annotations

import socket
import time

import pytest

from stackelberg_env.cli import main
from stackelberg_env.sweep import run_sweep

SPEC = {"base": "case1", "duration_s": 1.0, "grid": {"V2.x": [-2.0], "V2.lane": [2]}}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_unreachable_address_times_out_naming_it(tmp_path):
    address = f"127.0.0.1:{_free_port()}"
    start = time.monotonic()
    with pytest.raises(ValueError, match=rf"no Ray cluster answered at {address} within 2 s"):
        run_sweep(SPEC, tmp_path, backend="ray", address=address, ray_timeout_s=2.0, progress=False, plots=[])
    assert time.monotonic() - start < 15


def test_cli_option_and_its_check(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('base = "case1"\n[grid]\n"V2.x" = [-2.0]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--backend", "ray", "--address", "127.0.0.1:1", "--ray-timeout", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: --ray-timeout must be a number of seconds > 0")
    with pytest.raises(ValueError, match="ray_timeout_s must be a number of seconds > 0"):
        run_sweep(SPEC, tmp_path, backend="ray", address="127.0.0.1:1", ray_timeout_s=-1, progress=False)


@pytest.mark.slow
def test_a_listener_that_is_not_ray_times_out_too(tmp_path):
    """Something accepts connections at the address but is no Ray head: ray.init would wait for ever."""
    import subprocess
    import sys

    with socket.socket() as listener:
        listener.bind(("0.0.0.0", 0))
        listener.listen()
        address = f"127.0.0.1:{listener.getsockname()[1]}"
        code = (
            "import sys; from stackelberg_env.sweep import run_sweep\n"
            f"spec = {SPEC!r}\n"
            "try:\n"
            "    run_sweep(spec, sys.argv[1], backend='ray', address=sys.argv[2], ray_timeout_s=3.0, progress=False, plots=[])\n"
            "except ValueError as exc:\n"
            "    print(exc); sys.exit(3)\n"
        )
        start = time.monotonic()
        done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "o"), address], capture_output=True, text=True, timeout=90)
    assert done.returncode == 3, done.stderr[-2000:]
    assert done.stdout.startswith(f"no Ray cluster answered at {address} within 3 s (something accepts connections there")
    assert time.monotonic() - start < 60
