"""The scaling benchmark on a tiny configuration: one row per engine, the same results
everywhere, and its table."""

from tactile.bench.scaling import ScalingConfig, format_report, scaling_benchmark


def test_the_scaling_benchmark_times_each_engine_on_the_same_tasks():
    doc = scaling_benchmark(ScalingConfig(seeds=3, workers=(1,), repeats=1), quick=True)
    assert doc["benchmark"] == "scaling" and doc["tasks"] == 3
    serial, local = doc["rows"]
    assert (serial["engine"], local["engine"], local["workers"]) == ("serial", "local", 1)
    assert serial["vs_serial"] == 1.0 and serial["start_s"] < local["start_s"]
    assert local["speedup"] == 1.0 and serial["speedup"] is None
    assert serial["identical"] and local["identical"]
    assert local["per_task_ms"] == 1e3 * local["map_s"] / 3
    text = format_report(doc)
    assert "Scaling on local Dask clusters" in text and "3 tasks" in text
    assert text.count("\nlocal ") == 1 and text.count("\nserial ") == 1


def test_bench_scaling_runs_the_quick_configuration_with_quick(monkeypatch, capsys):
    import json

    from tactile.bench import scaling
    from tactile.cli import main

    seen = []

    def fake(config, *, quick):  # type: ignore[no-untyped-def]
        seen.append((config, quick))
        return {"benchmark": "scaling", "quick": quick}

    monkeypatch.setattr(scaling, "scaling_benchmark", fake)
    assert main(["bench", "scaling", "--quick", "--json"]) == 0
    assert seen == [(scaling.QUICK, True)]
    assert json.loads(capsys.readouterr().out) == {"benchmark": "scaling", "quick": True}
    assert main(["bench", "scaling", "--json"]) == 0
    assert seen[-1] == (scaling.FULL, False)
