#!/usr/bin/env python
"""Standalone scenario fuzzer (issue 10's fuzz acceptance).

    python tests/fuzz/run_fuzz.py --cases 10000 --seed 1 [--workers 2] [--run-accepted 200]

1. ``--cases N`` mutated scenarios (tests/fuzz/mutators.py; case ``i`` of seed ``s`` is
   ``random_mutant(s, i)``, reproducible alone with ``--case i``) through ``liaison validate``
   in long-lived worker processes (tests/fuzz/worker.py: 10 s and 1 GiB per case, a timed-out
   worker is killed, its stack dumped, and replaced), each judged by the property of
   tests/fuzz/harness.py: accepted, or rejected with clean located errors.
2. Every failing case is written to ``OUT/failures/<class>/`` (the first ``--save-per-class``
   of each class, with a ``.txt`` telling what was done and what came out), and the smallest
   case of each distinct class is minimised (delta debugging over lines) into
   ``OUT/minimised/``.
3. ``--run-accepted K``: K of the accepted scenarios, with ``duration_s`` cut to 4 h (and an
   ``after_day`` that was within the arc set to 0), through
   ``liaison run FILE --runs 2 --no-plots -o tmp.h5`` (the real entry point, a process each,
   60 s and 1 GiB over a plain short run's RSS).
4. A summary table on stdout and ``OUT/summary.json``.

Exit code: 0 if every case passed, 1 otherwise.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import random
import re
import shutil
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/, for `fuzz`

from fuzz import harness, mutators


def _slug(text: str, n: int = 60) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-")[:n] or "class"


def _kind(classes: list[str]) -> str:
    """The summary column of a failure."""
    if any(c in ("traceback", "traceback-printed", "crash") for c in classes):
        return "traceback"
    if "timeout" in classes:
        return "timeout"
    if "memory" in classes:
        return "memory"
    return "other"


def validate_phase(args, out: Path) -> tuple[list[dict], dict[int, mutators.Mutant]]:
    indices = args.case or list(range(args.start, args.start + args.cases))
    records: list[dict | None] = [None] * len(indices)
    failing: dict[int, mutators.Mutant] = {}
    next_job = iter(range(len(indices)))
    lock = threading.Lock()
    done = [0]
    t0 = time.monotonic()
    errors: list[BaseException] = []
    mutator_errors: list[tuple[int, str]] = []

    def work(worker_id: int) -> None:
        workdir = out / "workers" / f"w{worker_id}"
        with harness.Worker(args.timeout, args.mem_mb << 20, workdir) as worker:
            while True:
                with lock:
                    job = next(next_job, None)
                if job is None:
                    return
                i = indices[job]
                try:
                    mutant = mutators.random_mutant(args.seed, i)
                except Exception as exc:  # a bug of the mutator, not of liaison: skip the case
                    with lock:
                        mutator_errors.append((i, f"{type(exc).__name__}: {exc}"))
                    continue
                case, verdict = harness.check_mutant(worker, mutant)
                r = case.reply or {}
                record = {
                    "index": i,
                    "seed_file": mutant.seed,
                    "ops": list(mutant.ops),
                    "kinds": list(mutant.kinds),
                    "bytes": len(mutant.data),
                    "outcome": verdict.outcome,
                    "classes": verdict.classes,
                    "signature": verdict.signature,
                    "detail": verdict.detail,
                    "elapsed_s": round(case.elapsed_s, 4),
                    "peak_growth_mib": round(
                        (r.get("peak_rss_kb", 0) - r.get("rss_before_kb", 0)) / 1024, 1
                    ),
                    "exit_code": r.get("exit_code"),
                }
                with lock:
                    records[job] = record
                    if not verdict.ok:
                        failing[i] = mutant
                    done[0] += 1
                    if done[0] % args.progress == 0 or done[0] == len(indices):
                        n_fail = len(failing)
                        rate = done[0] / (time.monotonic() - t0)
                        print(
                            f"  validate: {done[0]}/{len(indices)} cases, {n_fail} failing, "
                            f"{rate:.1f} cases/s",
                            file=sys.stderr,
                            flush=True,
                        )

    def guarded(worker_id: int) -> None:
        try:
            work(worker_id)
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=guarded, args=(k,)) for k in range(args.workers)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    for i, text in mutator_errors:  # not counted in "cases": no file was made
        print(f"  case {i} skipped: the mutator failed ({text})")
    return [r for r in records if r is not None], failing


def save_failures(records, failing, out: Path, per_class: int) -> dict[str, dict]:
    """Group failures by signature; write the first cases of each; return the classes."""
    classes: dict[str, dict] = {}
    for rec in records:
        if rec["outcome"] != "failure":
            continue
        c = classes.setdefault(
            rec["signature"],
            {
                "signature": rec["signature"],
                "kind": _kind(rec["classes"]),
                "rules": rec["classes"],
                "count": 0,
                "indices": [],
                "ops": Counter(),
                "detail": rec["detail"],
                "smallest": rec["index"],
                "smallest_bytes": rec["bytes"],
            },
        )
        c["count"] += 1
        c["indices"].append(rec["index"])
        c["ops"].update(rec["kinds"])
        if rec["bytes"] < c["smallest_bytes"]:
            c["smallest"], c["smallest_bytes"] = rec["index"], rec["bytes"]
    for n, c in enumerate(sorted(classes.values(), key=lambda c: -c["count"]), 1):
        c["id"] = f"{n:02d}"
        folder = out / "failures" / f"{c['id']}-{_slug(c['signature'])}"
        folder.mkdir(parents=True, exist_ok=True)
        c["folder"] = str(folder)
        by_index = {r["index"]: r for r in records}
        for i in sorted(c["indices"], key=lambda i: by_index[i]["bytes"])[:per_class]:
            m = failing[i]
            (folder / f"case-{i}.yaml").write_bytes(m.data)
            rec = by_index[i]
            (folder / f"case-{i}.txt").write_text(
                f"case {i}: {m.describe()}\n"
                f"command: liaison validate case-{i}.yaml\n"
                f"rules broken: {', '.join(rec['classes'])}\n"
                f"class: {rec['signature']}\n"
                f"elapsed {rec['elapsed_s']} s, peak RSS growth {rec['peak_growth_mib']} MiB, "
                f"exit {rec['exit_code']}\n\n{rec['detail']}\n"
            )
    return classes


def minimise(classes, failing, args, out: Path) -> None:
    if not args.minimise_budget:
        return
    folder = out / "minimised"
    folder.mkdir(parents=True, exist_ok=True)
    with harness.Worker(args.timeout, args.mem_mb << 20, out / "workers" / "minimise") as w:
        for c in sorted(classes.values(), key=lambda c: c["id"]):
            slow = c["kind"] in ("timeout", "memory") or "crash" in c["rules"]
            if slow and not args.minimise_slow:
                continue
            mutant = failing[c["smallest"]]
            budget = args.minimise_budget if not slow else min(args.minimise_budget, 12)
            signature = c["signature"]

            def still_fails(data: bytes, mutant=mutant, signature=signature) -> bool:
                case = w.evaluate(data)
                verdict = harness.check_validate(
                    case,
                    probes=mutant.probes,
                    key_path_expected=harness.key_path_expected(mutant),
                    time_limit_s=args.timeout,
                    mem_limit_bytes=args.mem_mb << 20,
                )
                return verdict.signature == signature

            t0 = time.monotonic()
            small, tests = harness.ddmin_lines(mutant.data, still_fails, budget)
            path = folder / f"{c['id']}-{_slug(signature)}.yaml"
            path.write_bytes(small)
            c["minimised"] = str(path)
            c["minimised_bytes"] = len(small)
            print(
                f"  minimised class {c['id']}: {len(mutant.data):,} -> {len(small):,} bytes "
                f"({tests} tests, {time.monotonic() - t0:.1f} s)",
                file=sys.stderr,
                flush=True,
            )


def run_phase(records, args, out: Path) -> tuple[list[dict], dict]:
    accepted = [r["index"] for r in records if r["outcome"] == "accepted"]
    rng = random.Random(f"run-accepted:{args.seed}")
    chosen = sorted(rng.sample(accepted, min(args.run_accepted, len(accepted))))
    folder = out / "run"
    folder.mkdir(parents=True, exist_ok=True)
    # A plain short run first: warms the numba cache and gives the RSS the bound is over.
    base = mutators.load_seeds()[0]
    reference, _ = harness.short_arc(base.path.read_bytes())
    (folder / "reference.yaml").write_bytes(reference)
    ref = harness.run_cli(
        ["run", "reference.yaml", "--runs", "2", "--no-plots", "-o", "tmp.h5"],
        cwd=folder,
        timeout_s=600.0,
    )
    info = {
        "reference_exit": ref.returncode,
        "reference_elapsed_s": round(ref.elapsed_s, 2),
        "reference_peak_rss_mib": round(ref.peak_rss_kb / 1024, 1),
        "chosen": len(chosen),
        "accepted_available": len(accepted),
    }
    if ref.returncode not in (0, 1):
        print(f"  the reference short run failed:\n{ref.stderr[-3000:]}", file=sys.stderr)
    rss_limit_kb = ref.peak_rss_kb + (args.mem_mb << 10)
    results: list[dict] = []
    with harness.Worker(args.timeout, args.mem_mb << 20, out / "workers" / "run") as w:
        for n, i in enumerate(chosen, 1):
            mutant = mutators.random_mutant(args.seed, i)
            rec = {"index": i, "ops": list(mutant.ops), "seed_file": mutant.seed}
            try:
                data, note = harness.short_arc(mutant.data)
            except Exception as exc:
                data, note = mutant.data, f"not cut ({type(exc).__name__})"
            rec["cut"] = note
            case = w.evaluate(data)
            if harness.check_validate(case).outcome != "accepted":
                rec.update(outcome="cut-rejected", classes=[], signature="")
                results.append(rec)
                continue
            path = folder / f"case-{i}.yaml"
            path.write_bytes(data)
            result = harness.run_cli(
                ["run", path.name, "--runs", "2", "--no-plots", "-o", "tmp.h5"],
                cwd=folder,
                timeout_s=args.run_timeout,
                rss_limit_kb=rss_limit_kb,
            )
            verdict = harness.check_run(result, timeout_s=args.run_timeout)
            rec.update(
                outcome=verdict.outcome,
                classes=verdict.classes,
                signature=verdict.signature,
                detail=verdict.detail,
                exit_code=result.returncode,
                elapsed_s=round(result.elapsed_s, 2),
                peak_rss_mib=round(result.peak_rss_kb / 1024, 1),
            )
            if verdict.ok:
                path.unlink()
            else:
                (folder / f"case-{i}.txt").write_text(
                    f"case {i}: {mutant.describe()}\ncut: {note}\n"
                    f"command: liaison run case-{i}.yaml --runs 2 --no-plots -o tmp.h5\n"
                    f"exit {result.returncode}, {result.elapsed_s:.1f} s, peak RSS "
                    f"{result.peak_rss_kb / 1024:.0f} MiB\nclass: {verdict.signature}\n\n"
                    f"--- stdout (tail)\n{result.stdout[-3000:]}\n"
                    f"--- stderr (tail)\n{result.stderr[-6000:]}\n"
                )
            results.append(rec)
            if n % 10 == 0 or n == len(chosen):
                bad = sum(r["outcome"] == "failure" for r in results)
                print(f"  run: {n}/{len(chosen)}, {bad} failing", file=sys.stderr, flush=True)
    for name in ("tmp.h5",):
        (folder / name).unlink(missing_ok=True)
    shutil.rmtree(folder / "tmp_plots", ignore_errors=True)
    return results, info


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cases", type=int, default=2000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--start", type=int, default=0, help="first case index")
    p.add_argument("--case", type=int, action="append", help="only this case index (repeatable)")
    p.add_argument("--workers", type=int, default=1, help="worker processes (at most 2 here)")
    p.add_argument("--run-accepted", type=int, default=0, metavar="K")
    p.add_argument("--timeout", type=float, default=harness.TIME_LIMIT_S, help="s per case")
    p.add_argument("--mem-mb", type=int, default=harness.MEM_LIMIT_BYTES >> 20)
    p.add_argument("--run-timeout", type=float, default=harness.RUN_TIMEOUT_S)
    p.add_argument("--out", type=Path, default=None, help="output directory")
    p.add_argument("--save-per-class", type=int, default=5)
    p.add_argument("--minimise-budget", type=int, default=150, help="tests per class (0: off)")
    p.add_argument("--minimise-slow", action="store_true", help="also timeouts and memory")
    p.add_argument("--dump", type=Path, help="only write the cases' files into this directory")
    p.add_argument("--progress", type=int, default=100)
    args = p.parse_args(argv)

    if args.dump:
        args.dump.mkdir(parents=True, exist_ok=True)
        for i in args.case or range(args.start, args.start + args.cases):
            m = mutators.random_mutant(args.seed, i)
            (args.dump / f"case-{i}.yaml").write_bytes(m.data)
            print(f"case-{i}.yaml: {m.describe()}")
        return 0

    out = args.out or Path(tempfile.gettempdir()) / "liaison-fuzz" / f"seed-{args.seed}"
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    t0 = time.monotonic()
    records, failing = validate_phase(args, out)
    t_validate = time.monotonic() - t0
    classes = save_failures(records, failing, out, args.save_per_class)
    minimise(classes, failing, args, out)
    run_results, run_info = [], {}
    t1 = time.monotonic()
    if args.run_accepted:
        run_results, run_info = run_phase(records, args, out)
    t_run = time.monotonic() - t1

    outcomes = Counter(r["outcome"] for r in records)
    kinds = Counter(_kind(r["classes"]) for r in records if r["outcome"] == "failure")
    run_outcomes = Counter(r["outcome"] for r in run_results)
    run_kinds = Counter(_kind(r["classes"]) for r in run_results if r["outcome"] == "failure")
    run_classes: dict[str, dict] = defaultdict(lambda: {"count": 0, "indices": []})
    for r in run_results:
        if r["outcome"] == "failure":
            c = run_classes[r["signature"]]
            c["count"] += 1
            c["indices"].append(r["index"])
            c.setdefault("detail", r.get("detail", ""))
            c.setdefault("ops", r["ops"])
    elapsed = [r["elapsed_s"] for r in records]

    print()
    print(
        f"liaison fuzz: seed {args.seed}, {len(records)} cases, {args.workers} worker(s), "
        f"{t_validate:.0f} s validate + {t_run:.0f} s run; files in {out}"
    )
    print()
    print(
        f"{'phase':<10}{'cases':>7}{'accepted':>10}{'rejected':>10}{'tracebk':>9}"
        f"{'timeout':>9}{'memory':>8}{'other':>7}"
    )
    print(
        f"{'validate':<10}{len(records):>7}{outcomes['accepted']:>10}{outcomes['rejected']:>10}"
        f"{kinds['traceback']:>9}{kinds['timeout']:>9}{kinds['memory']:>8}{kinds['other']:>7}"
    )
    if args.run_accepted:
        ran = run_outcomes["ran"] + run_outcomes["ran-diverged"]
        print(
            f"{'run':<10}{len(run_results):>7}{ran:>10}{run_outcomes['cut-rejected']:>10}"
            f"{run_kinds['traceback']:>9}{run_kinds['timeout']:>9}{run_kinds['memory']:>8}"
            f"{run_kinds['other']:>7}"
        )
        print(
            "  (run: 'accepted' = ran with exit 0 or 1, 'rejected' = the 4 h cut made the file "
            "invalid, skipped)"
        )
    print()
    if elapsed:
        s = sorted(elapsed)
        print(
            f"validate time per case: median {s[len(s) // 2] * 1000:.0f} ms, "
            f"p99 {s[int(len(s) * 0.99)]:.2f} s, max {s[-1]:.2f} s"
        )
    print()
    if classes:
        print(f"{len(classes)} distinct failure classes of `liaison validate`:")
        for c in sorted(classes.values(), key=lambda c: c["id"]):
            ops = ", ".join(f"{k}" for k, _ in c["ops"].most_common(3))
            small = (
                f"; minimised: {c['minimised']} ({c['minimised_bytes']} B)"
                if "minimised" in c
                else ""
            )
            print(f"  [{c['id']}] {c['count']:>5} x {c['kind']:<9} {c['signature']}")
            print(f"        ops: {ops}; e.g. case {c['smallest']}{small}")
    if run_classes:
        print(f"{len(run_classes)} distinct failure classes of `liaison run` (accepted files):")
        for sig, c in sorted(run_classes.items(), key=lambda kv: -kv[1]["count"]):
            print(f"  {c['count']:>5} x {sig}")
            print(f"        e.g. case {c['indices'][0]}: {'; '.join(c['ops'])[:150]}")

    summary = {
        "seed": args.seed,
        # case i of a seed is the same only with the same mutators.py
        "mutators_sha256": hashlib.sha256(Path(mutators.__file__).read_bytes()).hexdigest(),
        "cases": len(records),
        "workers": args.workers,
        "time_limit_s": args.timeout,
        "mem_limit_mib": args.mem_mb,
        "validate_seconds": round(t_validate, 1),
        "run_seconds": round(t_run, 1),
        "validate": {
            "accepted": outcomes["accepted"],
            "rejected_cleanly": outcomes["rejected"],
            "failures": outcomes["failure"],
            "tracebacks": kinds["traceback"],
            "timeouts": kinds["timeout"],
            "memory_exceeded": kinds["memory"],
            "other_failures": kinds["other"],
            "median_case_s": sorted(elapsed)[len(elapsed) // 2] if elapsed else None,
            "max_case_s": max(elapsed) if elapsed else None,
        },
        "validate_classes": [
            {k: (dict(v) if isinstance(v, Counter) else v) for k, v in c.items() if k != "indices"}
            | {"indices": c["indices"][:50]}
            for c in sorted(classes.values(), key=lambda c: c["id"])
        ],
        "run": {
            **run_info,
            "ran": run_outcomes["ran"],
            "ran_diverged": run_outcomes["ran-diverged"],
            "cut_rejected": run_outcomes["cut-rejected"],
            "failures": run_outcomes["failure"],
            "tracebacks": run_kinds["traceback"],
            "timeouts": run_kinds["timeout"],
            "memory_exceeded": run_kinds["memory"],
            "other_failures": run_kinds["other"],
        },
        "run_classes": [{"signature": s, **c} for s, c in run_classes.items()],
        "cases_detail": records,
        "run_detail": run_results,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str))
    print(f"\nsummary: {out / 'summary.json'}")
    failed = outcomes["failure"] + run_outcomes["failure"]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
