"""The check the cluster tests share: a sweep of several scenes over seeds on an engine
against the serial one."""

import pathlib

from tests.strategies import TINY_SCENE, run_cli


def seeds_sweep_is_the_serial_one(folder: pathlib.Path, seeds: range, *flags: str) -> None:
    """``tactile sweep`` of two tiny scenes over ``--seeds`` with the engine ``flags``
    writes the same bytes as without them, and nothing on stderr."""
    (folder / "s.toml").write_text(TINY_SCENE)
    (folder / "t.toml").write_text(TINY_SCENE.replace("frames = 6", "frames = 4"))
    base = ["sweep", str(folder / "s.toml"), str(folder / "t.toml"),
            "--seeds", f"{seeds.start}:{seeds.stop}"]  # fmt: skip
    assert run_cli([*base, "--out", str(folder / "a.csv")])[0] == 0
    status, _, err = run_cli([*base, "--out", str(folder / "b.csv"), *flags])
    assert (status, err) == (0, "")
    for scene in "st":
        for seed in seeds:
            serial, distributed = (folder / f"{x}-{scene}-seed{seed}.csv" for x in "ab")
            assert serial.read_bytes() == distributed.read_bytes()
