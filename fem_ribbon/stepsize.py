"""Step control of a path: the increment grows after easy steps and is cut after hard ones.

One object replaces the increment bookkeeping that a load path and a continuation would each
do by hand (the model is FESTIM's `Stepsize`): `grow(iterations)` after a converged step,
`cut()` after a failed one, `failed` once the increment fell below its minimum.
"""
import dataclasses

__all__ = ["Stepsize"]


@dataclasses.dataclass
class Stepsize:
    """An increment within [minimum, maximum], grown by `growth` after a step of at most
    `easy` Newton iterations, kept after one of at most `hard`, cut by `cut` above that and
    after a failure."""
    initial: float
    minimum: float
    maximum: float
    growth: float = 1.5
    cut_factor: float = 0.5
    easy: int = 4
    hard: int = 8

    def __post_init__(self):
        if not 0.0 < self.minimum <= self.initial <= self.maximum:
            raise ValueError(f"step sizes must satisfy 0 < minimum <= initial <= maximum, got "
                             f"{self.minimum}, {self.initial}, {self.maximum}")
        self.value = self.initial
        self.cuts = 0  # consecutive cuts since the last converged step

    def grow(self, iterations):
        """After a converged step that took `iterations` Newton iterations."""
        self.cuts = 0
        if iterations <= self.easy:
            self.value = min(self.value * self.growth, self.maximum)
        elif iterations > self.hard:
            self.value = max(self.value * self.cut_factor, self.minimum)
        return self.value

    def cut(self):
        """After a failed step: the smaller increment to try, or None below the minimum."""
        self.cuts += 1
        if self.value <= self.minimum:
            return None
        self.value = max(self.value * self.cut_factor, self.minimum)
        return self.value

    @property
    def failed(self):
        """Whether the last cut could not go lower."""
        return self.value <= self.minimum and self.cuts > 0
