"""The import's YAML dumps with libyaml's emitter against PyYAML's pure-Python one (issue 20):
the same text, and the CPU of the import stage with each.

For every planning problem of the CommonRoad files given (default: the five of
``/work/shared/commonroad/`` and its ``dev/`` folder), the scenario is imported against the
family ``--library`` as ``solve-dp FILE.xml`` imports it (``load_commonroad``: the import's
text, then the scenario loaded from it, with its resolved text and planning hash), once with
each dumper (:data:`mplib.config.YAML_DUMPER`), ``--runs`` times alternating, in this process.
Printed per problem: whether the import's text, the resolved text and the planning hash are
identical under both, and the median CPU time (``time.process_time``: user + system of this
process, which moves far less with the machine's load than wall time) of the import with
each, and of its YAML dumps alone (every ``yaml.dump`` call), with their ratios.

Command: ``.venv/bin/python bench/bench_yaml_dump.py --library out/commonroad_dry/index.json
[--runs N] [FILES ...]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import yaml

from mplib import config
from mplib.adapters.commonroad import load_commonroad
from mplib.adapters.commonroad_batch import planning_problem_ids

SHARED = Path("/work/shared/commonroad")


DUMPS: list[float] = []
"""CPU seconds of each ``yaml.dump`` since the last :func:`imported`."""
_dump = yaml.dump


def _timed_dump(*args, **kwargs):
    t0 = time.process_time()
    try:
        return _dump(*args, **kwargs)
    finally:
        DUMPS.append(time.process_time() - t0)


yaml.dump = _timed_dump


def imported(xml: Path, problem: int, library: Path, dumper: type
             ) -> tuple[float, float, tuple]:
    """CPU seconds of one import with ``dumper`` and of its YAML dumps, and what it produced."""
    config.YAML_DUMPER = dumper
    DUMPS.clear()
    t0 = time.process_time()
    loaded, result = load_commonroad(xml, library_path=library, planning_problem=problem)
    return (time.process_time() - t0, sum(DUMPS),
            (result.text, loaded.resolved_yaml, loaded.planning_hash))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="*", type=Path)
    parser.add_argument("--library", type=Path, required=True, help="family index.json")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    if not yaml.__with_libyaml__:
        sys.exit("PyYAML was built without libyaml: nothing to compare")
    files = args.files or sorted(SHARED.glob("*.xml")) + sorted((SHARED / "dev").glob("*.xml"))
    print(f"{'scenario':28} {'identical':>9} {'python s':>9} {'libyaml s':>9} {'ratio':>6}"
          f" {'dumps python s':>14} {'libyaml s':>9} {'ratio':>6}")
    ratios, dump_ratios, same = [], [], 0
    problems = [(xml, p) for xml in files for p in planning_problem_ids(xml)]
    for xml, problem in problems:
        cpu = {yaml.SafeDumper: [], yaml.CSafeDumper: []}
        dumps = {yaml.SafeDumper: [], yaml.CSafeDumper: []}
        out = {}
        try:
            for _ in range(args.runs):
                for dumper in cpu:
                    seconds, dumped, out[dumper] = imported(xml, problem, args.library, dumper)
                    cpu[dumper].append(seconds)
                    dumps[dumper].append(dumped)
        except Exception as exc:  # a refused import: say so and go on
            print(f"{xml.stem:28} refused: {' '.join(str(exc).split())[:90]}", flush=True)
            continue
        py, c = (statistics.median(cpu[d]) for d in (yaml.SafeDumper, yaml.CSafeDumper))
        dpy, dc = (statistics.median(dumps[d]) for d in (yaml.SafeDumper, yaml.CSafeDumper))
        identical = out[yaml.SafeDumper] == out[yaml.CSafeDumper]
        same += identical
        ratios.append(py / c)
        dump_ratios.append(dpy / dc)
        name = xml.stem if len(planning_problem_ids(xml)) == 1 else f"{xml.stem}:{problem}"
        print(f"{name:28} {identical!s:>9} {py:9.3f} {c:9.3f} {py / c:6.2f} {dpy:14.3f} "
              f"{dc:9.3f} {dpy / dc:6.2f}", flush=True)
    print(f"\n{same} of {len(ratios)} imports identical; CPU python/libyaml, median (range): "
          f"import {statistics.median(ratios):.2f}x ({min(ratios):.2f}-{max(ratios):.2f}), "
          f"its dumps {statistics.median(dump_ratios):.2f}x ({min(dump_ratios):.2f}-"
          f"{max(dump_ratios):.2f}); {args.runs} runs each, alternating")


if __name__ == "__main__":
    main()
