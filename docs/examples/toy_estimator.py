"""A toy estimator through the protocol, benchmarked against the built-ins, then replayed.

    python docs/examples/toy_estimator.py       # quick suite (about a minute), then the viewer

or, from this folder, the same through the command line (docs/estimators.md):

    tactile bench estimator --suite quick --estimator toy_estimator:LeverArm --rrd toy.rrd
    tactile view toy.rrd
"""

import math

from tactile.bench.estimator import estimator_benchmark, format_estimator_report
from tactile.estimation.protocol import ObstacleEstimate


class LeverArm:
    """Put each loaded frame's contact on the straight whisker at the lever arm
    ``|m / fy|`` (moment = arm x force), and the obstacle at the mean of those points."""

    name = "lever-arm"

    def __init__(self, setup):
        self.sigma = setup.noise.sigma  # (N, N, N m)
        self.points, self.times = [], []

    def observe(self, frame):
        fx, fy, m = frame.loads
        if abs(fy) > 5 * self.sigma[1] and abs(m) > 5 * self.sigma[2]:
            x, y, angle = frame.base
            arm = abs(m / fy)
            self.points.append((x + arm * math.cos(angle), y + arm * math.sin(angle)))
            self.times.append(frame.t)

    def estimates(self):
        if not self.points:
            return []
        n = len(self.points)
        x, y = (sum(p[i] for p in self.points) / n for i in (0, 1))
        first, last = self.times[0], self.times[-1]
        return [ObstacleEstimate(x=x, y=y, radius=None, mu=None, covariance=None, frames=n,
                                 t_first=first, t_last=last, model="toy")]  # fmt: skip


def main(suite="quick", rrd="toy_estimator.rrd", view=True, **options):
    """Benchmark :class:`LeverArm` next to the built-ins, print the table, open the replay."""
    doc = estimator_benchmark({LeverArm.name: LeverArm}, suite=suite, rrd=rrd, **options)
    print(format_estimator_report(doc))
    if view:
        from tactile.recording import view as open_viewer

        open_viewer(rrd)
    return doc


if __name__ == "__main__":
    main()
