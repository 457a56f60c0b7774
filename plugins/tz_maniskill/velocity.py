"""The tracked target's velocity, from the positions it was seen at and their observation times.

The tracked grasp's position jumps between perceptions (another grasp on the same object, centred
on other points), so the difference of two consecutive positions is noisy. A least-squares line
through the positions of a short window averages the jumps out; the tray's motion is a smooth
sinusoid, close to linear over well under its period. The line's slope is the velocity about half
a window back, so a longer window trades the jumps' noise for lag (``executor.velocity_window_s``;
the maniskill README's choices).
"""

from __future__ import annotations

from collections import deque

import numpy as np

#: The fewest positions within the window a line is fitted through.
MIN_FIT_POINTS = 3


class VelocityEstimate:
    """Velocity (3,) m/s of a target seen at times ``t`` (s) and positions ``p`` (3,) m.

    The slope of a least-squares line through the positions seen within ``window_s`` (> 0) of the
    latest, once at least :data:`MIN_FIT_POINTS` of them are in it (zeros before). A slope as fast
    as ``max_speed`` (m/s) or faster is dropped: the previous estimate stands. Positions seen
    before a lost stretch stay in the window until time drops them.
    """

    def __init__(self, window_s: float, max_speed: float) -> None:
        if window_s <= 0:
            raise ValueError(f"velocity window must be > 0 s, got {window_s}")
        self.window_s, self.max_speed = float(window_s), float(max_speed)
        self.vel = np.zeros(3)
        self.seen_at: deque[tuple[float, np.ndarray]] = deque()

    def seen(self, t: float, p: np.ndarray) -> np.ndarray:
        """Take the position ``p`` (3,) seen at ``t`` (s; one not later than the last is ignored);
        returns the estimate (3,)."""
        if self.seen_at and t <= self.seen_at[-1][0]:
            return self.vel
        self.seen_at.append((float(t), np.asarray(p, dtype=np.float64)))
        while self.seen_at[0][0] < t - self.window_s:
            self.seen_at.popleft()
        v = self._fit()
        if v is not None and np.linalg.norm(v) < self.max_speed:
            self.vel = v
        return self.vel

    def _fit(self) -> np.ndarray | None:
        """The slope (3,) of the least-squares line through the window's positions (None with too few)."""
        if len(self.seen_at) < MIN_FIT_POINTS:
            return None
        t = np.array([s[0] for s in self.seen_at])
        p = np.stack([s[1] for s in self.seen_at])
        dt = t - t.mean()
        return (dt @ (p - p.mean(axis=0))) / float(dt @ dt)
