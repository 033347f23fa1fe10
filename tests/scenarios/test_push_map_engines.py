"""The engines of the push map: Ray refused in one line when missing or misused; and (slow) a 2 x 1 map of the
real closed loop on a Ray cluster started with ``ray start --head`` and reached with its address, against the
same map on the local process pool."""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.errors import ConfigError
from scenarios.push_map_engines import RAY_INSTALL_HINT, check_engine, open_engine

ROOT = Path(__file__).resolve().parents[2]


def test_a_missing_ray_is_refused_naming_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ConfigError) as error:
        check_engine("ray")
    message = str(error.value)
    assert "\n" not in message and "--engine ray" in message and RAY_INSTALL_HINT in message
    check_engine("local")  # the local engine does not need it
    with pytest.raises(ConfigError, match="ray extra"):
        with open_engine("ray", 1):
            pytest.fail("the engine opened without Ray")


def test_engine_options_that_do_not_fit_are_refused():
    with pytest.raises(ConfigError, match="--ray-address applies to --engine ray only"):
        check_engine("local", "auto")
    with pytest.raises(ConfigError, match="unknown engine 'dask'"):
        check_engine("dask")


def _ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return shutil.which("ray") is not None or (Path(sys.executable).parent / "ray").exists()


def _ray_command() -> str:
    local = Path(sys.executable).parent / "ray"
    return str(local) if local.exists() else "ray"


def _map_cells(path: Path) -> list[dict]:
    """The maps of a map.json, without the verdicts' reasons: those quote figures of the run (fall time, final CoM
    speed) that agree between engines to round-off only (a Ray worker is another process than a pool worker)."""
    maps = json.loads(path.read_text())["maps"]
    for push_map in maps:
        for cell in push_map["cells"]:
            cell.pop("fall_reasons")
            cell["trials"] = [{**trial, "reason": None} for trial in cell["trials"]]
    return maps


def _push_map(engine: str, out: Path, env: dict[str, str], *extra: str) -> list[dict]:
    """A 2 x 1 map (0 and 180 deg at phase 0; forces 0, 240, then 120 N per cell) of the real closed loop."""
    start = time.perf_counter()
    run = subprocess.run([sys.executable, str(ROOT / "run_sim.py"), "push-map", "--directions", "2", "--phases", "1",
                          "--max-force", "240", "--resolution", "120", "--engine", engine, *extra, "--out", str(out),
                          "--quiet"], capture_output=True, text=True, cwd=ROOT, env=env, timeout=900)
    assert run.returncode == 0, run.stderr
    print(f"{engine}: {time.perf_counter() - start:.1f} s")
    assert json.loads((out / "map.json").read_text())["engine"] == engine
    return _map_cells(out / "map.json")


@pytest.mark.slow
@pytest.mark.skipif(not _ray_available(), reason="needs the ray extra")
def test_a_ray_cluster_given_by_its_address_gives_the_map_of_the_local_pool(tmp_path):
    """``ray start --head`` (without address randomisation, as docs/push_map.md says), then ``--ray-address``: the
    same forces, verdicts, max pushes and figures as the local engine (measured on 2 free cores: Ray 35.1 s, local
    28.4 s)."""
    from scenarios.workers import without_address_randomisation

    port = "6391"
    # Ray 2.61 requires token authentication on every cluster: the head and the client share this one
    env = {**os.environ, "PYTHONHASHSEED": "0", "RAY_AUTH_TOKEN": secrets.token_hex(32)}
    with without_address_randomisation():
        started = subprocess.run([_ray_command(), "start", "--head", f"--port={port}", "--num-cpus=2",
                                  "--include-dashboard=false", "--disable-usage-stats"],
                                 capture_output=True, text=True, env=env, timeout=180)
    try:
        assert started.returncode == 0, started.stderr
        on_ray = _push_map("ray", tmp_path / "ray", env, "--ray-address", f"127.0.0.1:{port}")
    finally:
        subprocess.run([_ray_command(), "stop"], capture_output=True, env=env, timeout=120)
    local = _push_map("local", tmp_path / "local", env)
    assert on_ray == local
    cells = local[0]["cells"]
    assert [cell["direction_deg"] for cell in cells] == [0.0, 180.0]
    assert all(cell["trials"][0]["force_N"] == 0.0 and cell["trials"][0]["verdict"] == "recovered" for cell in cells)
    assert all([trial["force_N"] for trial in cell["trials"]][:2] == [0.0, 240.0] for cell in cells)
