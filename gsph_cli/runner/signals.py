"""SIGINT/SIGTERM for the whole of a run, from start-up to exit.

The first signal decides the exit code (130/143). Until the run takes its output folder
(the deck, the particles) it raises Interrupted at once; from then on it is only noted,
except inside interruptible() (the JIT compile, a trial step), where it raises, so that
a long compile does not have to finish first; the stepping loop stops at the next step
with its state saved. Every later signal is absorbed: the clean-up it would cut short is what
saves the state.
"""

import signal
import threading
from contextlib import contextmanager

EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}


class Interrupted(BaseException):
    """A signal arrived while the run could stop at once (not an Exception: no handler
    of errors may swallow it)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class SignalGuard:
    def __init__(self, raising: bool = True):
        self.received: int | None = None
        self.raising = raising
        self._previous: dict = {}

    @property
    def exit_code(self) -> int:
        return EXIT_SIGNAL.get(self.received, 130)

    def install(self) -> "SignalGuard":
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._note) for s in EXIT_SIGNAL}
        return self

    def restore(self) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous = {}

    def ignore_until_exit(self) -> None:
        """For a program about to exit: the interpreter's shutdown resets Python handlers to
        the default (a late signal would kill it with -2/-15), but leaves SIG_IGN alone."""
        if self._previous:
            for s in EXIT_SIGNAL:
                signal.signal(s, signal.SIG_IGN)

    def hold(self) -> None:
        """From now on signals are only noted."""
        self.raising = False

    @contextmanager
    def interruptible(self):
        """Interrupted at a signal inside (the JIT compile, the first trial step), or at
        once for one noted before."""
        was, self.raising = self.raising, True
        try:
            self._raise_pending()
            yield
        finally:
            self.raising = was

    def _raise_pending(self) -> None:
        if self.raising and self.received is not None:
            raise Interrupted(self.received)

    def _note(self, signum, frame) -> None:
        if self.received is not None:
            return  # a second signal: absorbed
        self.received = signum
        if self.raising:
            raise Interrupted(signum)
