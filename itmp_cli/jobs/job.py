"""A job: a unit of work any engine can run, pickled to its worker with its inputs, and the key of
those inputs that resume compares (runner.py)."""

from __future__ import annotations

import hashlib
import json
import os
import socket
from typing import Any, Protocol


class Job(Protocol):
    """A unit of work any engine can run. It is pickled to its worker, so it carries its inputs."""

    @property
    def name(self) -> str:
        """Unique within a run: the name of its result file, and how the engines tell jobs apart."""
        ...

    @property
    def key(self) -> str:
        """A hash of everything its result depends on (resume compares it): ``input_key`` of them."""
        ...

    @property
    def noun(self) -> str:
        """What it is, for messages: "mission"."""
        ...

    @property
    def doing(self) -> str:
        """What a worker does with it, for messages: "planning this mission"."""
        ...

    def run(self) -> Any:
        """Do the work, in a worker; the outcome goes back to the runner (pickled)."""
        ...

    def lost(self, why: str) -> Any:
        """The outcome to record when the workers die on it each time (``why`` says how)."""
        ...


def input_key(inputs: Any) -> str:
    """A hash of JSON-able inputs, the same on every machine and every run (the keys sorted)."""
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode("utf-8")).hexdigest()


def worker_id() -> str:
    """host:pid of this process: which worker ran a job, as its result records it."""
    return f"{socket.gethostname()}:{os.getpid()}"
