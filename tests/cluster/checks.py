"""The check the cluster tests share: a seeds sweep on an engine against the serial one."""

import pathlib

from tests.strategies import TINY_SCENE, run_cli


def seeds_sweep_is_the_serial_one(folder: pathlib.Path, seeds: range, *flags: str) -> None:
    """``tactile sweep --seeds`` of the tiny scene with the engine ``flags`` writes the
    same bytes as without them, and nothing on stderr."""
    (folder / "s.toml").write_text(TINY_SCENE)
    base = ["sweep", str(folder / "s.toml"), "--seeds", f"{seeds.start}:{seeds.stop}"]
    assert run_cli([*base, "--out", str(folder / "a.csv")])[0] == 0
    status, _, err = run_cli([*base, "--out", str(folder / "b.csv"), *flags])
    assert (status, err) == (0, "")
    for seed in seeds:
        serial, distributed = (folder / f"{x}-seed{seed}.csv" for x in "ab")
        assert serial.read_bytes() == distributed.read_bytes()
