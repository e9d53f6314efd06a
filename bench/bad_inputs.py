"""Every bad input of issue 9, section 3, through the installed `mplib`: exit status and message.

Not a timing: it prints a Markdown table (case, exit status, the message on stderr, and
whether stdout stayed JSON-only where --json was given) so the behaviour can be read and
compared between versions. Run it from the checkout:

    .venv/bin/python bench/bad_inputs.py

It works in a temporary folder and needs a few minutes (two cases solve a DP).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np
import yaml

from mplib.library.schema import value_function_file

ROOT = Path(__file__).resolve().parents[1]
MPLIB = str(Path(sys.executable).with_name("mplib"))
CONFIGS = ROOT / "configs"


def scenario(tmp: Path, name: str, change) -> Path:
    data = yaml.safe_load((CONFIGS / "scenarios" / "corner_drift.yaml").read_text())
    change(data)
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def vehicle(tmp: Path, name: str, change) -> Path:
    data = yaml.safe_load((CONFIGS / "vehicles" / "paper_car.yaml").read_text())
    change(data)
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    trims = yaml.safe_load((CONFIGS / "trims" / "default.yaml").read_text())
    trims["vehicle"] = str(path)
    cfg = tmp / f"trims_{name}.yaml"
    cfg.write_text(yaml.safe_dump(trims, sort_keys=False))
    return cfg


def cases(tmp: Path) -> list[tuple[str, list[str]]]:
    lib = tmp / "lib.h5"
    shutil.copy(CONFIGS.parent / "libraries" / "paper_car_mu055.h5", lib)
    subprocess.run([MPLIB, "solve-dp", "corner_drift", "--library", str(lib)],
                   capture_output=True, check=True)
    (tmp / "latin.yaml").write_bytes("name: caf\xe9\n".encode("latin-1"))
    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefgh", "bcdefghi", strict=True))
    (tmp / "bomb.yaml").write_text(bomb)
    (tmp / "deep.yaml").write_text("[" * 20000)
    (tmp / "dup.yaml").write_text("name: a\nname: b\n")
    trims = yaml.safe_load((CONFIGS / "trims" / "default.yaml").read_text())
    trims["vehicle"] = str(CONFIGS / "vehicles" / "paper_car.yaml")
    trims["trims"][0].setdefault("fix", {})["vx"] = float("nan")
    (tmp / "trim_nan.yaml").write_text(yaml.safe_dump(trims))
    links = {}
    for kind in ("soft_loop", "external", "vf_attr", "clothoid_shape"):
        path = tmp / f"{kind}.h5"
        shutil.copy(lib, path)
        # the value function inside the library (schema 1.0), where these cases damage it
        with h5py.File(value_function_file(lib, "corner_drift")) as src, \
                h5py.File(path, "r+") as f:
            src.copy("value_functions/corner_drift", f, "value_functions/corner_drift")
            vf = f["value_functions/corner_drift"]
            if kind == "soft_loop":
                vf["loop"] = h5py.SoftLink("/value_functions")
            elif kind == "external":
                f["trims/ext"] = h5py.ExternalLink("other.h5", "/trims/straight")
            elif kind == "vf_attr":
                del vf.attrs["trims"]
            else:
                del f["clothoid/alpha_front"]
                f["clothoid/alpha_front"] = np.zeros((3, 3))
        links[kind] = str(path)
    (tmp / "exists.txt").write_text("keep me")
    big = scenario(tmp, "big_grid", lambda d: d["grid"].update(
        x=[-5.0, 45.0, 0.01], y=[-6.0, 50.0, 0.01], psi_step_deg=1.0))
    s = str
    lib_ = ["--library", s(lib)]
    return [
        ("non-UTF-8 YAML", ["plan", s(tmp / "latin.yaml")]),
        ("inf mass", ["trims", s(vehicle(
            tmp, "inf_mass", lambda d: d.update(mass_kg=float("inf"))))]),
        ("inf yaw inertia", ["trims", s(vehicle(
            tmp, "inf_iz", lambda d: d.update(yaw_inertia_kgm2=float("inf"))))]),
        ("NaN tyre coefficient", ["trims", s(vehicle(
            tmp, "nan_tire", lambda d: d["tire"]["lateral"].update(C=float("nan"))))]),
        ("trim vx: .nan", ["trims", s(tmp / "trim_nan.yaml")]),
        ("YAML alias bomb (1.2 KB)", ["plan", s(tmp / "bomb.yaml")]),
        ("20,000 nested [", ["plan", s(tmp / "deep.yaml")]),
        ("duplicate YAML key", ["plan", s(tmp / "dup.yaml")]),
        ("grid step larger than its range", ["solve-dp", s(scenario(
            tmp, "step", lambda d: d["grid"].update(x=[-5.0, 45.0, 80.0]))), *lib_]),
        ("coast_times: [.inf]", ["solve-dp", s(scenario(
            tmp, "coast", lambda d: d["grid"].update(coast_times=[float("inf")]))), *lib_]),
        ("NaN obstacle vertex", ["solve-dp", s(scenario(tmp, "obst", lambda d: d.update(
            obstacles=[{"kind": "polygon", "vertices": [[0, 0], [1, 0], [1, float("nan")]]}]))),
            *lib_]),
        ('name: "."', ["solve-dp", s(scenario(tmp, "dot", lambda d: d.update(name="."))), *lib_]),
        ("name: a/b", ["solve-dp", s(scenario(tmp, "slash", lambda d: d.update(name="a/b"))),
                       *lib_]),
        ("NaN tracking_weights", ["solve-dp", s(scenario(tmp, "tw", lambda d: d["costs"].update(
            tracking_weights=[1.0, float("nan"), 0.0, 0.1]))), *lib_]),
        ("NaN sim.mpc.Q", ["simulate", s(scenario(tmp, "q", lambda d: d["sim"].update(
            mpc={"Q": [1.0, float("nan"), 1.0, 1.0, 1.0, 1.0]}))), *lib_]),
        ("allow pattern matching nothing", ["solve-dp", s(scenario(
            tmp, "allow", lambda d: d["primitives"].update(allow=["nosuch*"]))), *lib_]),
        ("target set off the road", ["solve-dp", s(scenario(
            tmp, "target", lambda d: d.update(target={"x": [0.0, 5.0], "y": [20.0, 25.0]}))),
            *lib_]),
        ("start off the grid", ["solve-dp", s(scenario(
            tmp, "start", lambda d: d["start"].update(pose=[-15.0, 0.0, 0.0]))), *lib_]),
        ("a grid of 50 billion states", ["solve-dp", s(big), *lib_]),
        ("--from nan,0,0,straight", ["plan", "corner_drift", *lib_, "--from",
                                     "nan,0,0,straight"]),
        ("--exclude '*'", ["plan", "corner_drift", *lib_, "--exclude", "*"]),
        ("--png into a missing folder", ["plan", "corner_drift", *lib_, "--png",
                                         s(tmp / "missing" / "p.png")]),
        ("--png onto an existing non-PNG file", ["simulate", "corner_drift", *lib_, "--png",
                                                  s(tmp / "exists.txt")]),
        ("--png with an .h5 suffix", ["plan", "corner_drift", *lib_, "--png", s(tmp / "x.h5")]),
        ("/value_functions missing an attribute", ["plan", "corner_drift", "--library",
                                                   links["vf_attr"]]),
        ("/clothoid with a bad shape", ["inspect", links["clothoid_shape"]]),
        ("HDF5 soft-link loop", ["inspect", links["soft_loop"]]),
        ("HDF5 external link", ["inspect", links["external"]]),
        ("a library where a scenario goes", ["solve-dp", s(lib)]),
        ("text with [/x] (markup)", ["plan", "[/x]"]),
        ("simulate --out over its input library", ["simulate", "corner_drift", *lib_, "--out",
                                                   s(lib)]),
        ("trims --out over a full library", ["trims", "--out", s(lib)]),
        ("trims --out /dev/null", ["trims", "--out", "/dev/null"]),
        ("--json with qp_solver: osqp (stdout JSON only)", ["simulate", s(scenario(
            tmp, "osqp", lambda d: (d["sim"].update(duration=1.0, mpc={"qp_solver": "osqp"}),
                                    d.update(expect={})))),
            *lib_, "--json"]),
    ]


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        print("| case | exit | stderr (last line) | s |")
        print("|---|---|---|---|")
        for name, args in cases(tmp):
            t0 = time.perf_counter()
            res = subprocess.run([MPLIB, *args], capture_output=True, text=True, cwd=tmp)
            took = time.perf_counter() - t0
            lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
            last = lines[-1].replace(str(tmp) + "/", "").replace("|", "\\|") if lines else ""
            if "--json" in args and res.returncode == 0:
                json.loads(res.stdout)
                last = f"stdout is JSON only ({len(res.stdout)} bytes); {last}"
            if "Traceback" in res.stderr:
                last = "TRACEBACK " + last
            print(f"| {name} | {res.returncode} | {last[:160]} | {took:.1f} |")


if __name__ == "__main__":
    main()
