"""Benchmarks: ``tactile bench TARGET`` and the modules behind it.

* :mod:`tactile.bench.contact`: the contact solvers side by side (``contact``);
* :mod:`tactile.bench.sweep`: the costs of scene sweeps (``sweep``);
* :mod:`tactile.bench.estimator`: estimators on the standard suite (``estimator``),
  whose sweeps are :mod:`tactile.bench.suite`;
* :mod:`tactile.bench.stress`: the numerical-stability stress harness (``stress``);
* :mod:`tactile.bench.scaling`: one task list in this process and on local Dask
  clusters of 1 and 2 workers (``scaling``);
* :mod:`tactile.bench.profile`: where the general paths' time goes (``profile``);
* :mod:`tactile.bench.textbook_solvers`: hand-written solvers the contact benchmark
  compares the library's with;
* :mod:`tactile.bench.report` and :mod:`tactile.bench.timing`: what every benchmark
  shares (documents, tables, cold timing).

:func:`run_bench` is the command's entry point. Each benchmark is imported only when it
runs, so importing this package imports no numerics.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["TARGETS", "run_bench"]

#: The targets of ``tactile bench`` besides ``all``, in the order ``all`` runs them.
TARGETS = ("contact", "sweep", "estimator", "stress", "scaling", "profile")


def _target(target: str, quick: bool) -> tuple[dict[str, Any], Callable[[dict[str, Any]], str]]:
    """One benchmark's JSON document (NaN as null) and its report formatter."""
    from tactile.bench.report import clean

    if target == "sweep":
        from tactile.bench import sweep

        return clean(sweep.sweep_benchmark(quick=quick)), sweep.format_report
    if target == "estimator":
        from tactile.bench.estimator import estimator_benchmark, format_estimator_report

        doc = estimator_benchmark({}, suite="quick" if quick else "standard")
        return clean(doc), format_estimator_report
    if target == "stress":
        from tactile.bench import stress

        return clean(stress.stress_benchmark(quick=quick)), stress.format_report
    if target == "scaling":
        from tactile.bench import scaling

        doc = scaling.scaling_benchmark(scaling.QUICK if quick else scaling.FULL, quick=quick)
        return clean(doc), scaling.format_report
    if target == "profile":
        from tactile.bench import profile

        doc = profile.profile_benchmark(profile.QUICK if quick else profile.FULL, quick=quick)
        return clean(doc), profile.format_report
    from tactile.bench import contact

    config = contact.QUICK if quick else contact.FULL
    return clean(contact.contact_benchmark(config, quick=quick)), contact.format_report


def run_bench(
    target: str,
    *,
    as_json: bool = False,
    quick: bool = False,
    markdown: str | None = None,
    counts: Sequence[str] = (),
) -> int:
    """Entry point of ``tactile bench``; prints tables (or JSON) and returns the exit status.

    Parameters
    ----------
    target : {"contact", "sweep", "estimator", "stress", "scaling", "profile", "all"}
        What to benchmark (``contact``: :mod:`tactile.bench.contact`; ``sweep``:
        :mod:`tactile.bench.sweep`; ``estimator``: the built-ins on the standard suite,
        :mod:`tactile.bench.estimator`; ``stress``: the stress harness,
        :mod:`tactile.bench.stress`; ``scaling``: :mod:`tactile.bench.scaling`;
        ``profile``: :mod:`tactile.bench.profile`; ``all``: the six in turn, one JSON
        document with a key each).
    as_json : bool
        Print one JSON document (keys in each benchmark's module docstring) instead of
        tables.
    quick : bool
        Use the tiny configuration (a few seconds) instead of the full one.
    markdown : str, optional
        ``all`` only: write the page of every report (:mod:`tactile.bench.page`, the
        repository's BENCHMARKS.md) to this path, atomically, instead of printing them.
    counts : sequence of str
        With ``markdown``: test-count reports (JSON) to add to the page; read before any
        benchmark runs.

    Returns
    -------
    int
        0 on success, 1 when the stress run has an outcome that is not converged,
        blocked or a reported failure, 2 for an unknown target.
    """
    if target == "all":
        from tactile.bench.page import markdown_page, page_report, read_counts

        clock = time.perf_counter()
        counted = [(os.path.splitext(os.path.basename(p))[0], read_counts(p)) for p in counts]
        docs = {name: _target(name, quick) for name in TARGETS}
        ok = all(d.get("ok", True) for d, _ in docs.values())
        if markdown is not None:
            from tactile.fileio import write_text

            flags = [*(["--quick"] if quick else []), "--markdown", markdown,
                     *(f"--counts {p}" for p in counts)]  # fmt: skip
            command = " ".join(["tactile bench all", *flags])
            reports = [(name, d, page_report(name, d, report(d)))
                       for name, (d, report) in docs.items()]  # fmt: skip
            write_text(markdown, markdown_page(reports, counted, command=command,
                                               seconds=time.perf_counter() - clock))  # fmt: skip
            return 0 if ok else 1
        doc = {"benchmark": "all", "quick": quick, **{k: d for k, (d, _) in docs.items()}}
        text = "\n".join(report(d) for d, report in docs.values())
        sys.stdout.write(json.dumps(doc, allow_nan=False) + "\n" if as_json else text)
        return 0 if ok else 1
    if target in TARGETS:
        doc, report = _target(target, quick)
    else:
        print(f"tactile: error: bench: unknown target {target!r}", file=sys.stderr)
        return 2
    sys.stdout.write(json.dumps(doc, allow_nan=False) + "\n" if as_json else report(doc))
    return 0 if doc.get("ok", True) else 1
