"""A fake executor for the searches' stop requests: chosen submissions run at once, the others never start (a busy
worker or cluster), so that a stop request finds them pending."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor, Future


class StallingExecutor(Executor):
    """Runs a submission at once when ``starts(args)`` (the submitted call's arguments) says so; the others stay
    pending in :attr:`pending`, never started."""

    def __init__(self, starts: Callable[[tuple], bool]) -> None:
        self.starts, self.pending = starts, []

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        future: Future = Future()
        if self.starts(args):
            future.set_result(fn(*args))
        else:
            self.pending.append(future)
        return future


def first_submissions(count: int) -> Callable[[tuple], bool]:
    """A ``starts`` that lets the first ``count`` submissions run."""
    remaining = [count]

    def starts(args: tuple) -> bool:
        remaining[0] -= 1
        return remaining[0] >= 0

    return starts
